// Central-slice resampling: sample the spectrum on the plane perpendicular to the view, then
// inverse 2-D transform it into the projection (Fourier projection-slice theorem).
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstring>
#include <memory>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/memory.h"
#include "fvr/projection.h"
#include "fvr/settings.h"
#include "fvr/threads.h"
#include "resample/gather.h"
#include "resample/slice_tiles.h"
#include "resample/spectrum_grid.h"
#include "resample/taps.h"
#include "resample/width_dispatch.h"
#include "util/check.h"
#include "util/fft_plans.h"
#include "util/instantiate.h"
#include "view/slice_probe.h"
#include "view/view_slice.h"

namespace fvr::detail {

namespace {

// Energy thresholding (ProjectOptions::energy_threshold): samples in bricks with energy <=
// level are skipped; per row, the samples taken and skipped and the bound of what was skipped.
struct EnergySkip {
  const EnergyMap* map = nullptr;
  float level = -1;
  double kernel_l1_cubed = 1;
  std::vector<long> sampled, skipped;
  std::vector<double> skipped_bound;
};

// The samples [c0, c1) of row k2 (c1 - c0 <= Chunk) into sums, for views without energy
// thresholding or depth cueing and a width compiled one by one: the chunk's weights and rows first
// (prepare_run), then their loads and multiply-adds alone, so that the samples' tap polynomials
// neither wait on nor hold up the loads of the sample before (docs/performance.md, "The gathers in
// passes").
template <int W, int Chunk, typename T>
[[gnu::always_inline]] inline void gather_chunk(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                                const SliceGrid& s, Vec3 base, long k2, long c0,
                                                long c1, std::complex<T>* sums) {
  PreparedGather<W, T> prepared[Chunk];
  bool ready[Chunk], flip[Chunk];
  prepare_run<W, T, Chunk>(G, taps, base, s.step1, c0, c1 - c0, prepared, ready, flip);
  for (long k1 = c0; k1 < c1; ++k1) {
    std::complex<T> v;
    bool mirrored = flip[k1 - c0];
    if (ready[k1 - c0]) {
      v = gather_prepared<W>(G, prepared[k1 - c0]);
    } else {
      Vec3 kappa = base + static_cast<double>(k1) * s.step1;
      mirrored = kappa.x < 0;
      if (mirrored) kappa = -kappa;
      v = interpolate_w<W>(G, taps, kappa);
    }
    // Phi(-kappa) = conj Phi(kappa) for a real volume (and its zero derivative -conj 0, as
    // resample_row's own loop has it)
    std::complex<T> dv = 0;
    if (mirrored) {
      v = std::conj(v);
      dv = -std::conj(dv);
    }
    if (s.light.active) v = s.light.combine(v, dv, k1, k2);
    sums[k1 - c0] = v;
  }
}

// One run of row k2 of the slice: samples [k1a, k1b), those outside the Nyquist box zero, each
// multiplied by `weight` and written to out[k1] (or added to it). `j` is the row's index in
// the transform, `row_phase` its centring phase. With `Energy`, the samples in skipped bricks
// are zero and counted in `energy`; without it the sample loop has no test for them. With
// `Cue`, each sample's derivative along the view is gathered too (depth cueing).
template <int W, typename T, bool Energy, bool Cue>
FVR_TARGET_CLONES void resample_row(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                    const SliceGrid& s, EnergySkip* energy, long j, long k2,
                                    std::complex<double> row_phase, double weight, bool add,
                                    long k1a, long k1b, std::complex<T>* out) {
  const int w = taps_width<W>(taps);
  const Vec3 base = static_cast<double>(k2) * s.step2;
  auto [k1_begin, k1_end] = inside_box(base, s.step1, s.L1 / 2);
  k1_end = std::abs(k2) > s.k2_limit ? -1 : std::min(k1_end, s.k1_limit);
  const long b = std::clamp<long>(k1_begin, k1a, k1b), e = std::clamp<long>(k1_end + 1, b, k1b);
  if (!add) {
    std::fill(out + k1a, out + b, std::complex<T>(0));
    std::fill(out + e, out + k1b, std::complex<T>(0));
  }
  if (b < e) {
    const Vec3 first = base + static_cast<double>(b) * s.step1;
    const Vec3 last = base + static_cast<double>(e - 1) * s.step1;
    check_run_in_box(first, last);
    check_footprint<W>(G, w, first.x);
    check_footprint<W>(G, w, last.x);
  }
  const bool any_face = s.halve_face[0] || s.halve_face[1] || s.halve_face[2];
  const std::complex<T> row_factor(row_phase * (s.scale * weight));
  const double taper2 = s.weighted ? s.taper2[j] : 1;
  [[maybe_unused]] long skipped = 0;
  [[maybe_unused]] double skipped_bound = 0;
  // The gathers of a chunk of the run first, then each sample's factor (the centring phases, the
  // scale and weight, and the face and filter weights where a view has them) in a loop of its
  // own: a plain view's gathers loop then ends at the sum, which the compiler keeps tighter
  // (bench/results/design-choices.txt). A chunk is a tile's row (slice_tiles.h), but runs of
  // any length are split.
  constexpr long kChunk = 32;
  std::complex<T> sums[kChunk];
  for (long c0 = b; c0 < e; c0 += kChunk) {
    const long c1 = std::min(e, c0 + kChunk);
    if constexpr (W > 0 && !Energy && !Cue) {
      gather_chunk<W, kChunk>(G, taps, s, base, k2, c0, c1, sums);
    } else {
      for (long k1 = c0; k1 < c1; ++k1) {
        Vec3 kappa = base + static_cast<double>(k1) * s.step1;
        const bool mirrored = kappa.x < 0;
        if (mirrored) kappa = -kappa;
        if constexpr (Energy) {
          // Is the sample's brick among the skipped ones?
          const EnergyMap& map = *energy->map;
          const long brick = map.brick_at(kappa, G.padded);
          if (map.energy[brick] <= energy->level) {
            double bound = weight * s.scale * energy->kernel_l1_cubed * map.bound[brick];
            if (s.weighted)
              bound *= std::abs(s.taper1[k1] * taper2 *
                                s.filter.response(std::hypot(k1 * s.d1, k2 * s.d2)));
            skipped_bound += 2 * bound;  // the sample and its Hermitian partner
            ++skipped;
            sums[k1 - c0] = 0;
            continue;
          }
        }
        std::complex<T> v, dv = 0;
        if constexpr (Cue)
          v = interpolate_dw<W>(G, taps, kappa, s.light.delta, dv);
        else
          v = interpolate_w<W>(G, taps, kappa);
        if (mirrored) {
          // Phi(-kappa) = conj Phi(kappa) for a real volume, so its derivative flips sign too
          v = std::conj(v);
          dv = -std::conj(dv);
        }
        if (s.light.active) v = s.light.combine(v, dv, k1, k2);
        sums[k1 - c0] = v;
      }
    }
    if (!any_face && !s.weighted) {
      if (add)
        for (long k1 = c0; k1 < c1; ++k1)
          out[k1] += multiply(sums[k1 - c0], multiply(row_factor, std::complex<T>(s.phase1[k1])));
      else
        for (long k1 = c0; k1 < c1; ++k1)
          out[k1] = multiply(sums[k1 - c0], multiply(row_factor, std::complex<T>(s.phase1[k1])));
      continue;
    }
    for (long k1 = c0; k1 < c1; ++k1) {
      std::complex<T> f = multiply(row_factor, std::complex<T>(s.phase1[k1]));
      if (any_face) f *= static_cast<T>(face_weight(s, base + static_cast<double>(k1) * s.step1));
      if (s.weighted) {
        const double e1 = k1 * s.d1, e2 = k2 * s.d2;
        f *= static_cast<T>(s.taper1[k1] * taper2 * s.filter.response(std::hypot(e1, e2)));
      }
      if (add)
        out[k1] += multiply(sums[k1 - c0], f);
      else
        out[k1] = multiply(sums[k1 - c0], f);
    }
  }
  if constexpr (Energy) {
    energy->sampled[j] += e - b;
    energy->skipped[j] += skipped;
    energy->skipped_bound[j] += skipped_bound;
  }
}

template <typename T>
using RowFn = void (*)(const SpectrumGrid<T>&, const TapTables<T>&, const SliceGrid&, EnergySkip*,
                       long, long, std::complex<double>, double, bool, long, long,
                       std::complex<T>*);

// Row j of the transform over [k1a, k1b). The image's Nyquist row (j = L2/2) stands for the
// two lines k2 = -L2/2 and +L2/2 on the edge of the integration square: the trapezoid rule
// weighs each of them one half (docs/conventions.md). The Nyquist column k1 = L1/2 needs nothing:
// the real inverse transform takes the real part of its line, which is the same average.
template <typename T>
void transform_row(RowFn<T> row, const SpectrumGrid<T>& G, const TapTables<T>& taps,
                   const SliceGrid& s, EnergySkip* energy, long j, long k1a, long k1b,
                   std::complex<T>* out) {
  if (j != s.L2 / 2) {
    row(G, taps, s, energy, j, j < s.L2 / 2 ? j : j - s.L2, s.phase2[j], 1, false, k1a, k1b, out);
    return;
  }
  const long n = s.L2 / 2;
  row(G, taps, s, energy, j, -n, s.phase2[j], 0.5, false, k1a, k1b, out);
  row(G, taps, s, energy, j, n, std::conj(s.phase2[j]), 0.5, true, k1a, k1b, out);
}

// The row resampler compiled for the kernel's width (dispatched once per view), with energy
// thresholding, with the derivatives of depth cueing (never both: check_request), or plain.
template <typename T>
RowFn<T> row_function(int width, bool energy, bool cue) {
  return dispatch_resampler_width(width, [energy, cue](auto w) -> RowFn<T> {
    constexpr int W = decltype(w)::value;
    return energy ? &resample_row<W, T, true, false>
                  : (cue ? &resample_row<W, T, false, true> : &resample_row<W, T, false, false>);
  });
}

// Resamples the central plane of a view, row by row (k2), over the Hermitian half k1 >= 0,
// into `slice` (L2 rows of L1/2 + 1 samples), in tiles (slice_tiles.h).
template <typename T>
void resample_slice(const SpectrumGrid<T>& G, const Kernel& kernel, const SliceGrid& s,
                    EnergySkip* energy, int threads, std::complex<T>* slice) {
  const TapTables<T> taps(kernel);
  const RowFn<T> row = row_function<T>(kernel.width(), energy != nullptr, s.light.cued);
  const long half = s.L1 / 2 + 1;
  const int w = kernel.width();
  for_each_tile_row(
      s.L2, half, threads,
      [&](long j, long k1) {
        const Vec3 base = static_cast<double>(j < s.L2 / 2 ? j : j - s.L2) * s.step2;
        const Vec3 kappa = base + static_cast<double>(k1) * s.step1;
        if (std::abs(kappa.x) <= 0.5 && std::abs(kappa.y) <= 0.5 && std::abs(kappa.z) <= 0.5)
          prefetch_taps(G, w, kappa);
      },
      [&](long j, long k0, long k1) {
        transform_row(row, G, taps, s, energy, j, k0, k1, slice + j * half);
      });
}

// The front end of a Fourier view: the request checked and its half slice and real plane
// costed, then the slice grid.
template <typename T>
SliceGrid fourier_slice(const SpectrumGrid<T>& G, const VolumeGeometry& geom, const View& view,
                        const ProjectOptions& options, double period_factor,
                        std::size_t memory_limit) {
  SliceGrid s = view_slice(
      geom, G.centre, view, options, period_factor, memory_limit, [](const std::array<int, 2>& L) {
        const double half_bytes = (L[0] / 2 + 1.0) * L[1] * sizeof(std::complex<T>);
        const double plane_bytes = static_cast<double>(L[0]) * L[1] * sizeof(T);
        return half_bytes + plane_bytes;
      });
  s.light = slice_lighting(options.lighting, geom, G.centre, G.padded, view, s.d1, s.d2);
  return s;
}

}  // namespace

template <typename T>
SliceGrid fourier_view_slice(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view,
                             const ProjectOptions& options, std::size_t memory_limit) {
  if (options.lighting.cued() && plan.kernel.degree() == 0)
    throw UsageError("depth cueing needs the kernel's derivative: not with the nearest kernel");
  return fourier_slice(G, plan.geometry, view, options, plan.settings.period, memory_limit);
}

template <typename T>
void resample_view_slice(const TransformPlan& plan, const SpectrumGrid<T>& G, const SliceGrid& s,
                         std::complex<T>* slice) {
  resample_slice(G, plan.kernel, s, nullptr, plan.threads, slice);
}

template <typename T>
Image finish_view(const View& view, const SliceGrid& s, std::complex<T>* slice, T* plane,
                  int threads, ProjectStats* stats) {
  // Inverse 2-D transform and crop to the image
  fft_plan<T>(FftKind::c2r_2d, s.L2, s.L1)->execute_c2r(slice, plane, threads);
  Image img(view.width, view.height, view.pixel_spacing);
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a)
      img.at(a, b) = static_cast<float>(plane[static_cast<std::size_t>(b) * s.L1 + a]);
  if (stats) {
    *stats = ProjectStats{};
    stats->period = std::min(s.L1, s.L2) * view.pixel_spacing;
  }
  return img;
}

template <typename T>
Image project_view(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view,
                   const ProjectOptions& options, ProjectStats* stats) {
  const Kernel& kernel = plan.kernel;
  const int threads = plan.threads;
  // Check the request, then what it costs, before allocating anything
  const SliceGrid s = fourier_view_slice(plan, G, view, options, plan.memory_limit);
  std::optional<EnergySkip> energy;
  if (options.energy_threshold > 0) {
    energy.emplace();
    energy->map = &G.energy_map();
    energy->level = energy->map->level(options.energy_threshold);
    energy->kernel_l1_cubed = std::pow(kernel_l1(kernel), 3);
    energy->sampled.assign(s.L2, 0);
    energy->skipped.assign(s.L2, 0);
    energy->skipped_bound.assign(s.L2, 0.0);
  }

  // Resample the central plane, transform, crop
  const auto work = G.workspaces.take();
  work->reserve(static_cast<std::size_t>(s.L2) * (s.L1 / 2 + 1),
                static_cast<std::size_t>(s.L2) * s.L1);
  std::complex<T>* slice = work->slice.data();
  resample_slice(G, kernel, s, energy ? &*energy : nullptr, threads, slice);
  Image img = finish_view(view, s, slice, work->plane.data(), threads, stats);
  if (stats && energy) {
    float peak = 0;
    for (float p : img.pixels) peak = std::max(peak, std::abs(p));
    long total = 0, skip = 0;
    double bound = 0;
    for (long j = 0; j < s.L2; ++j) {
      total += energy->sampled[j];
      skip += energy->skipped[j];
      bound += energy->skipped_bound[j];
    }
    stats->skipped_fraction = total > 0 ? static_cast<double>(skip) / total : 0;
    stats->error_bound = peak > 0 ? bound / peak : (bound > 0 ? INFINITY : 0);
  }
  return img;
}

template <typename T, typename Out>
void project_linear(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view,
                    Out* pixels) {
  const int threads = plan.threads;
  const SliceGrid s = fourier_slice(G, plan.geometry, view, ProjectOptions{}, plan.settings.period,
                                    plan.memory_limit);
  const auto work = G.workspaces.take();
  work->reserve(static_cast<std::size_t>(s.L2) * (s.L1 / 2 + 1),
                static_cast<std::size_t>(s.L2) * s.L1);
  resample_slice(G, plan.kernel, s, nullptr, threads, work->slice.data());
  fft_plan<T>(FftKind::c2r_2d, s.L2, s.L1)
      ->execute_c2r(work->slice.data(), work->plane.data(), threads);
  const T* plane = work->plane.data();
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a)
      pixels[static_cast<std::size_t>(b) * view.width + a] =
          static_cast<Out>(plane[static_cast<std::size_t>(b) * s.L1 + a]);
}

template <typename T>
SliceSamples slice_samples(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view,
                           const ProjectOptions& options) {
  if (options.energy_threshold > 0)
    throw UsageError("slice samples are taken without energy thresholding");
  const SliceGrid s =
      fourier_slice(G, plan.geometry, view, options, plan.settings.period, plan.memory_limit);
  const std::size_t count = static_cast<std::size_t>(s.L2) * (s.L1 / 2 + 1);
  FftwArray<std::complex<T>> slice(count);
  resample_slice(G, plan.kernel, s, nullptr, plan.threads, slice.data());
  SliceSamples out;
  out.L1 = s.L1;
  out.L2 = s.L2;
  out.samples.assign(slice.data(), slice.data() + count);
  return out;
}

template <typename T>
std::complex<double> transform_at(const TransformPlan& plan, const SpectrumGrid<T>& G, Vec3 eta) {
  const VolumeGeometry& geom = plan.geometry;
  const Vec3 kappa = index_frequency(geom, eta);
  for (int a = 0; a < 3; ++a)
    if (std::abs(kappa[a]) > 0.5 + 1e-6) return 0;
  const bool mirrored = kappa.x < 0;
  std::complex<double> v(interpolate(G, plan.kernel, mirrored ? -kappa : kappa));
  if (mirrored) v = std::conj(v);
  return voxel_volume(geom) * std::polar(1.0, -kTwoPi * dot(eta, centre_world(geom, G.centre))) * v;
}

#define FVR_SLICE(T)                                                                               \
  template SliceGrid fourier_view_slice(const TransformPlan&, const SpectrumGrid<T>&, const View&, \
                                        const ProjectOptions&, std::size_t);                       \
  template void resample_view_slice(const TransformPlan&, const SpectrumGrid<T>&,                  \
                                    const SliceGrid&, std::complex<T>*);                           \
  template Image finish_view(const View&, const SliceGrid&, std::complex<T>*, T*, int,             \
                             ProjectStats*);                                                       \
  template std::complex<double> transform_at(const TransformPlan&, const SpectrumGrid<T>&, Vec3);  \
  template SliceSamples slice_samples(const TransformPlan&, const SpectrumGrid<T>&, const View&,   \
                                      const ProjectOptions&);                                      \
  template Image project_view(const TransformPlan&, const SpectrumGrid<T>&, const View&,           \
                              const ProjectOptions&, ProjectStats*);
FVR_FOR_EACH_PRECISION(FVR_SLICE)
#undef FVR_SLICE
#define FVR_LINEAR(T, Out) \
  template void project_linear(const TransformPlan&, const SpectrumGrid<T>&, const View&, Out*);
FVR_FOR_EACH_PRECISION_AND_DATA(FVR_LINEAR)
#undef FVR_LINEAR

}  // namespace fvr::detail
