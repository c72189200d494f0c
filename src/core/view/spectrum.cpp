// Spectrum: zero-pad, premultiply, 3-D FFT, phase-centre, Hermitian ghost columns.
#include "fvr/spectrum.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <new>
#include <numbers>
#include <type_traits>
#include <variant>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/threads.h"
#include "resample/spectrum_grid.h"
#include "resample/taps.h"
#include "util/instantiate.h"
#include "view/period.h"
#include "view/quadrature/quadrature_view.h"
#include "view/slice_probe.h"
#include "view/spectrum_access.h"
#include "view/view_slice.h"

namespace fvr {

using detail::SpectrumGrid;

namespace detail {

float EnergyMap::level(double fraction) const {
  if (fraction <= 0 || sorted.empty()) return -1;
  const double budget = fraction * total;
  const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), budget);
  const std::size_t count = static_cast<std::size_t>(it - cumulative.begin());
  return count == 0 ? -1.f : sorted[count - 1];
}

template <typename T>
const EnergyMap& SpectrumGrid<T>::energy_map() const {
  std::call_once(energy_once, [&] {
    EnergyMap& e = energy;
    const long b = EnergyMap::kBrick, half = padded[0] / 2;
    e.bricks = {half / b + 1, (padded[1] + b - 1) / b, (padded[2] + b - 1) / b};
    const std::size_t count = static_cast<std::size_t>(e.bricks[0] * e.bricks[1] * e.bricks[2]);
    e.energy.assign(count, 0.f);
    std::vector<float> peak(count, 0.f);
    // Sum |G|^2 per brick; columns 0 < m_x < M_x/2 stand for two frequencies
    for (long z = 0; z < padded[2]; ++z)
      for (long y = 0; y < padded[1]; ++y) {
        const std::complex<T>* row_data = at(0, y, z);
        for (long x = 0; x <= half; ++x) {
          const double a2 = std::norm(std::complex<double>(row_data[x]));
          const long k = e.brick(x, y, z);
          e.energy[k] += static_cast<float>((x == 0 || x == half ? 1 : 2) * a2);
          peak[k] = std::max(peak[k], static_cast<float>(std::sqrt(a2)));
        }
      }
    // Dilate the peaks by one brick (a kernel footprint spans at most two bricks per axis)
    e.bound.assign(count, 0.f);
    const auto& n = e.bricks;
    for (long z = 0; z < n[2]; ++z)
      for (long y = 0; y < n[1]; ++y)
        for (long x = 0; x < n[0]; ++x) {
          float m = 0;
          for (long dz = -1; dz <= 1; ++dz)
            for (long dy = -1; dy <= 1; ++dy)
              for (long dx = -1; dx <= 1; ++dx) {
                const long xx = x + dx, yy = (y + dy + n[1]) % n[1], zz = (z + dz + n[2]) % n[2];
                if (xx < 0 || xx >= n[0]) continue;
                m = std::max(m, peak[(zz * n[1] + yy) * n[0] + xx]);
              }
          e.bound[(z * n[1] + y) * n[0] + x] = m;
        }
    e.sorted = e.energy;
    std::sort(e.sorted.begin(), e.sorted.end());
    e.cumulative.resize(count);
    double run = 0;
    for (std::size_t i = 0; i < count; ++i) e.cumulative[i] = run += e.sorted[i];
    e.total = run;
  });
  return energy;
}

#define FVR_GRID(T) template struct SpectrumGrid<T>;
FVR_FOR_EACH_PRECISION(FVR_GRID)
#undef FVR_GRID

}  // namespace detail

std::string to_string(Precision p) {
  return p == Precision::single ? "float" : "double";
}

std::string to_string(Transform t) {
  return t == Transform::fourier ? "fourier" : "hartley";
}

std::string to_string(Quadrature q) {
  return q == Quadrature::lattice ? "lattice" : "gauss";
}

std::int64_t fft_size(std::int64_t n) {
  for (std::int64_t m = std::max<std::int64_t>(2, n + (n & 1));; m += 2) {
    std::int64_t r = m;
    for (int f : {2, 3, 5})
      while (r % f == 0) r /= f;
    if (r == 1) return m;
  }
}

namespace detail {

long ghost_columns(int width) {
  return width / 2 + 2;
}

// The resampler loads the x taps of a sample as whole vectors of padded_width(width) elements,
// starting at the first tap, ceil(u - width/2) >= -(width/2); the last one starts at most at
// M_x/2 - width/2 + 1. Zero columns after the right ghosts keep those loads inside the row.
long tail_columns(int width) {
  const long vector = padded_width(width);
  return std::max(0L, vector - width / 2 - ghost_columns(width));
}

long row_length(long mx, int width) {
  return mx / 2 + 1 + 2 * ghost_columns(width) + tail_columns(width);
}

std::array<long, 3> padded_size_for(std::array<std::int64_t, 3> n, const Settings& s) {
  std::array<long, 3> m{};
  const long min_size = 2 * ghost_columns(s.width) + 2;
  for (int a = 0; a < 3; ++a)
    m[a] = static_cast<long>(fft_size(std::max<std::int64_t>(
        min_size, static_cast<std::int64_t>(std::ceil(s.oversampling * n[a] - 1e-9)))));
  return m;
}

}  // namespace detail

namespace detail {

template <typename T, typename S>
void premultiply(const VolumeGeometry& vol, const S* data, const Kernel& kernel,
                 const std::array<long, 3>& padded, const std::array<long, 3>& centre, int threads,
                 const std::function<T*(long y, long z)>& row, bool premultiply_on, long z_first,
                 long z_count) {
  // 1 / spatial response per axis, on the true voxel positions relative to the centre voxel
  std::array<std::vector<double>, 3> inv;
  for (int a = 0; a < 3; ++a) {
    inv[a].resize(vol.size[a]);
    for (long i = 0; i < vol.size[a]; ++i)
      inv[a][i] = premultiply_on
                      ? 1.0 / kernel.spatial(static_cast<double>(i - centre[a]) / padded[a])
                      : 1.0 / kernel.spatial(0);
  }
  const long planes = z_count < 0 ? static_cast<long>(vol.size[2]) - z_first : z_count;
  parallel_for(planes, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < vol.size[1]; ++y) {
        T* dst = row(y, z_first + z);
        const double wyz = inv[1][y] * inv[2][z_first + z];
        const S* src = data + static_cast<std::size_t>((z * vol.size[1] + y) * vol.size[0]);
        for (long x = 0; x < vol.size[0]; ++x) dst[x] = static_cast<T>(src[x] * wyz * inv[0][x]);
      }
  });
}

template void premultiply<float, float>(const VolumeGeometry&, const float*, const Kernel&,
                                        const std::array<long, 3>&, const std::array<long, 3>&, int,
                                        const std::function<float*(long, long)>&, bool, long, long);
template void premultiply<float, double>(const VolumeGeometry&, const double*, const Kernel&,
                                         const std::array<long, 3>&, const std::array<long, 3>&,
                                         int, const std::function<float*(long, long)>&, bool, long,
                                         long);
template void premultiply<double, float>(const VolumeGeometry&, const float*, const Kernel&,
                                         const std::array<long, 3>&, const std::array<long, 3>&,
                                         int, const std::function<double*(long, long)>&, bool, long,
                                         long);
template void premultiply<double, double>(const VolumeGeometry&, const double*, const Kernel&,
                                          const std::array<long, 3>&, const std::array<long, 3>&,
                                          int, const std::function<double*(long, long)>&, bool,
                                          long, long);

template <typename T>
void layout_grid(SpectrumGrid<T>& G, const std::array<std::int64_t, 3>& size,
                 const Settings& settings) {
  for (int a = 0; a < 3; ++a) {
    G.n[a] = static_cast<long>(size[a]);
    G.centre[a] = G.n[a] / 2;
  }
  G.padded = padded_size_for(size, settings);
  G.ghost = ghost_columns(settings.width);
  G.tail = tail_columns(settings.width);
  G.row = row_length(G.padded[0], settings.width);
  G.z_first = 0;
  G.z_stored = G.owned = G.padded[2];
  G.data = HugeArray<std::complex<T>>(static_cast<std::size_t>(G.padded[2] * G.padded[1] * G.row));
}

#define FVR_LAYOUT(T) \
  template void layout_grid(SpectrumGrid<T>&, const std::array<std::int64_t, 3>&, const Settings&);
FVR_FOR_EACH_PRECISION(FVR_LAYOUT)
#undef FVR_LAYOUT

std::array<std::vector<std::complex<double>>, 3> centre_ramps(const std::array<long, 3>& padded,
                                                              const std::array<long, 3>& centre) {
  constexpr double two_pi = 2 * std::numbers::pi;
  std::array<std::vector<std::complex<double>>, 3> ramp;
  for (int a = 0; a < 3; ++a) {
    ramp[a].resize(padded[a]);
    for (long m = 0; m < padded[a]; ++m)
      ramp[a][m] =
          std::polar(1.0, two_pi * static_cast<double>((m * centre[a]) % padded[a]) / padded[a]);
  }
  return ramp;
}

template <typename T>
void fill_ghosts(SpectrumGrid<T>& G, int threads) {
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2];
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        const long ym = (My - y) % My, zm = (Mz - z) % Mz;
        const std::complex<T>* mirror = G.at(0, ym, zm);
        std::complex<T>* row = G.at(0, y, z);
        for (long x = 1; x <= G.ghost; ++x) {
          row[-x] = std::conj(mirror[x]);
          row[Mx / 2 + x] = std::conj(mirror[Mx / 2 - x]);
        }
      }
  });
}

#define FVR_GHOSTS(T) template void fill_ghosts(SpectrumGrid<T>&, int);
FVR_FOR_EACH_PRECISION(FVR_GHOSTS)
#undef FVR_GHOSTS

template <typename T, typename S>
std::unique_ptr<SpectrumGrid<T>> build_spectrum_grid(const TransformPlan& p, const S* data,
                                                     const SpectrumOptions& opt) {
  const VolumeGeometry& vol = p.geometry;
  const int threads = p.threads;
  auto grid = std::make_unique<SpectrumGrid<T>>();
  auto& G = *grid;
  layout_grid(G, vol.size, p.settings);
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2];
  const auto report = [&](const char* stage, double f) {
    if (opt.progress) opt.progress(stage, f);
  };

  // The in-place 3-D real-to-complex transform's plan, before the grid is filled (a measured
  // plan overwrites its arrays)
  const int n[3] = {static_cast<int>(Mz), static_cast<int>(My), static_cast<int>(Mx)};
  const int embed_real[3] = {n[0], n[1], static_cast<int>(2 * G.row)};
  const int embed_cplx[3] = {n[0], n[1], static_cast<int>(G.row)};
  if (opt.measure_plans) report("planning", 0);
  const FftwThreads planning_threads(threads);  // measured as it will run
  const Plan<T> plan("the 3-D transform", [&] {
    return plan_measured<T>(opt.measure_plans, [&](unsigned flags) {
      return Fftw<T>::r2c_3d_inplace(n, embed_real, embed_cplx, reinterpret_cast<T*>(G.at(0, 0, 0)),
                                     G.at(0, 0, 0), flags);
    });
  });

  // Premultiply into the zero-padded grid (rows start at complex index 0, ghosts zero)
  report("premultiply", 0);
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        std::complex<T>* row = G.at(-G.ghost, y, z);
        std::fill(row, row + G.row, std::complex<T>(0));
      }
  });
  premultiply<T, S>(
      vol, data, p.kernel, G.padded, G.centre, threads,
      [&](long y, long z) { return reinterpret_cast<T*>(G.at(0, y, z)); }, p.premultiply);

  // In-place 3-D real-to-complex transform
  report("transform", 0.1);
  plan.execute(threads);
  report("transform", 0.9);

  // Phase-centre on voxel c: multiply by exp(+2 pi i m.c / M)
  const auto ramp = centre_ramps(G.padded, G.centre);
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        const std::complex<double> ryz = ramp[1][y] * ramp[2][z];
        std::complex<T>* row = G.at(0, y, z);
        for (long x = 0; x <= Mx / 2; ++x)
          row[x] = std::complex<T>(std::complex<double>(row[x]) * ryz * ramp[0][x]);
      }
  });

  // Hermitian ghost columns: G(m) = conj G(-m), periodic in every axis
  fill_ghosts(G, threads);
  report("transform", 1);
  return grid;
}

#define FVR_BUILD(T, S)                                                \
  template std::unique_ptr<SpectrumGrid<T>> build_spectrum_grid<T, S>( \
      const TransformPlan&, const S*, const SpectrumOptions&);
FVR_FOR_EACH_PRECISION_AND_DATA(FVR_BUILD)
#undef FVR_BUILD

}  // namespace detail

using detail::padded_size_for;
using detail::row_length;

struct Spectrum::Impl {
  detail::TransformPlan plan;
  std::variant<std::unique_ptr<SpectrumGrid<float>>, std::unique_ptr<SpectrumGrid<double>>,
               std::unique_ptr<detail::HartleyGrid<float>>,
               std::unique_ptr<detail::HartleyGrid<double>>>
      grid;
};

double Spectrum::estimate_bytes(std::array<std::int64_t, 3> size, const Settings& s) {
  const auto m = padded_size_for(size, s);
  const double real = s.precision == Precision::single ? 4 : 8;
  if (s.transform == Transform::hartley)  // all columns, real, plus the periodic tail
    return static_cast<double>(m[0] + 16) * static_cast<double>(m[1]) * static_cast<double>(m[2]) *
           real;
  const double row = static_cast<double>(row_length(m[0], s.width));
  const double elem = 2 * real;
  return row * static_cast<double>(m[1]) * static_cast<double>(m[2]) * elem;
}

Spectrum::Spectrum(const Volume& volume, const SpectrumOptions& options)
    : Spectrum((validate(volume), VolumeView(volume)), options) {}

Spectrum::Spectrum(const VolumeView& voxels, const SpectrumOptions& options) {
  // Check the volume and the request
  const VolumeGeometry& geom = voxels.geometry;
  validate_geometry(geom);
  if (!voxels.data == !voxels.data_double)
    throw UsageError("a volume view holds float or double voxels: exactly one of the two");
  if (const auto bad = count_nonfinite(voxels); bad > 0)
    throw Error("the volume has " + std::to_string(bad) +
                " NaN or infinite voxels; replace them before rendering");
  impl_ = std::make_unique<Impl>(Impl{detail::TransformPlan(geom, options), {}});
  const detail::TransformPlan& plan = impl_->plan;
  const Settings& settings = plan.settings;
  require_memory(estimate_bytes(geom.size, settings), options.memory_limit,
                 "the " + to_string(settings.precision) + " spectrum");
  // The grid of the precision asked for, from voxels of either type
  const auto build = [&](const auto* data) {
    using S = std::remove_cv_t<std::remove_pointer_t<decltype(data)>>;
    if (settings.transform == Transform::hartley) {
      if (options.progress) options.progress("transform", 0);
      if (plan.single())
        impl_->grid = detail::build_hartley<float, S>(plan, data);
      else
        impl_->grid = detail::build_hartley<double, S>(plan, data);
      if (options.progress) options.progress("transform", 1);
    } else if (plan.single()) {
      impl_->grid = detail::build_spectrum_grid<float, S>(plan, data, options);
    } else {
      impl_->grid = detail::build_spectrum_grid<double, S>(plan, data, options);
    }
  };
  if (voxels.data)
    build(voxels.data);
  else
    build(voxels.data_double);
}

Spectrum::~Spectrum() = default;
Spectrum::Spectrum(Spectrum&&) noexcept = default;
Spectrum& Spectrum::operator=(Spectrum&&) noexcept = default;

Image Spectrum::project(const View& view, const ProjectOptions& options,
                        ProjectStats* stats) const {
  const detail::TransformPlan& plan = impl_->plan;
  if (plan.settings.quadrature == Quadrature::gauss)
    return std::visit(
        [&](const auto& grid) {
          return detail::project_by_quadrature(plan, *grid, view, options, stats);
        },
        impl_->grid);
  ProjectStats local;
  ProjectStats& st = stats ? *stats : local;
  Image img = std::visit(
      [&](const auto& grid) { return detail::project_view(plan, *grid, view, options, &st); },
      impl_->grid);
  st.tolerance_met = !plan.tolerance_asked;
  return img;
}

void Spectrum::project(const std::vector<View>& views,
                       const std::function<void(std::size_t, Image&&)>& sink,
                       const ProjectOptions& options) const {
  // All threads on one view at a time: neighbouring parts of one slice share the spectrum's
  // cache lines, so this beats one view per thread (bench/results/design-choices.txt).
  for (std::size_t i = 0; i < views.size(); ++i) sink(i, project(views[i], options));
}

std::vector<Image> Spectrum::project(const std::vector<View>& views) const {
  std::vector<Image> images(views.size());
  project(views, [&](std::size_t i, Image&& img) { images[i] = std::move(img); });
  return images;
}

std::complex<double> Spectrum::transform(Vec3 eta) const {
  return std::visit([&](const auto& grid) { return detail::transform_at(impl_->plan, *grid, eta); },
                    impl_->grid);
}

namespace detail {

struct SpectrumAccess {
  static const Spectrum::Impl& impl(const Spectrum& s) { return *s.impl_; }
};

const TransformPlan& spectrum_plan(const Spectrum& spectrum) {
  return SpectrumAccess::impl(spectrum).plan;
}

template <typename T>
const SpectrumGrid<T>* fourier_grid(const Spectrum& spectrum) {
  const auto* grid =
      std::get_if<std::unique_ptr<SpectrumGrid<T>>>(&SpectrumAccess::impl(spectrum).grid);
  return grid ? grid->get() : nullptr;
}
template const SpectrumGrid<float>* fourier_grid(const Spectrum&);
template const SpectrumGrid<double>* fourier_grid(const Spectrum&);

SliceSamples slice_samples(const Spectrum& spectrum, const View& view,
                           const ProjectOptions& options) {
  const Spectrum::Impl& impl = SpectrumAccess::impl(spectrum);
  const auto sample = [&](const auto& grid) -> SliceSamples {
    using Grid = std::decay_t<decltype(*grid)>;
    if constexpr (std::is_same_v<Grid, SpectrumGrid<float>> ||
                  std::is_same_v<Grid, SpectrumGrid<double>>)
      return slice_samples(impl.plan, *grid, view, options);
    else
      throw UsageError("slice samples are kept by Fourier spectra only");
  };
  return std::visit(sample, impl.grid);
}

std::complex<double> stored_sample(const Spectrum& spectrum, std::array<long, 3> m) {
  const auto at = [&](const auto& grid) -> std::complex<double> {
    using Grid = std::decay_t<decltype(*grid)>;
    if constexpr (std::is_same_v<Grid, SpectrumGrid<float>> ||
                  std::is_same_v<Grid, SpectrumGrid<double>>) {
      std::array<long, 3> w{};
      for (int a = 0; a < 3; ++a)
        w[a] = ((m[a] % grid->padded[a]) + grid->padded[a]) % grid->padded[a];
      if (w[0] <= grid->padded[0] / 2) return std::complex<double>(*grid->at(w[0], w[1], w[2]));
      // G(m) = conj G(-m)
      for (int a = 0; a < 3; ++a) w[a] = (grid->padded[a] - w[a]) % grid->padded[a];
      return std::conj(std::complex<double>(*grid->at(w[0], w[1], w[2])));
    } else {
      throw UsageError("stored samples are read from Fourier spectra only");
    }
  };
  return std::visit(at, SpectrumAccess::impl(spectrum).grid);
}

}  // namespace detail

const VolumeGeometry& Spectrum::geometry() const {
  return impl_->plan.geometry;
}
const Settings& Spectrum::settings() const {
  return impl_->plan.settings;
}
const Kernel& Spectrum::kernel() const {
  return impl_->plan.kernel;
}
int Spectrum::threads() const {
  return impl_->plan.threads;
}

std::array<std::int64_t, 3> Spectrum::padded_size() const {
  return std::visit(
      [](const auto& g) {
        return std::array<std::int64_t, 3>{g->padded[0], g->padded[1], g->padded[2]};
      },
      impl_->grid);
}

std::size_t Spectrum::bytes() const {
  return std::visit([](const auto& g) { return g->data.size() * sizeof(g->data[0]); }, impl_->grid);
}

}  // namespace fvr
