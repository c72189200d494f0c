// The resampler's adjoint: slice samples listed as the forward forms them, spread onto the half
// spectrum with the same tap polynomials, ghost columns folded back.
#include "tomography/spread.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "fvr/threads.h"
#include "resample/gather.h"
#include "resample/taps.h"
#include "resample/width_dispatch.h"
#include "util/instantiate.h"

namespace fvr::detail {

std::vector<SliceSample> slice_sample_list(const SliceGrid& s, int threads, double radius) {
  // The lines (a row j holds one, the Nyquist row two) and their runs of k1, then the samples
  // of each line written in parallel at its offset
  struct Line {
    long j, k2, begin, end;
    std::complex<double> phase;
    double weight;
  };
  std::vector<Line> lines;
  const auto add = [&](long j, long k2, std::complex<double> phase, double weight) {
    auto [b, e] = inside_box(static_cast<double>(k2) * s.step2, s.step1, s.L1 / 2);
    e = std::abs(k2) > s.k2_limit ? -1 : std::min(e, s.k1_limit);
    if (radius < HUGE_VAL) {
      const double y = static_cast<double>(k2) * s.d2, room = radius * radius - y * y;
      e = room < 0 ? -1 : std::min(e, static_cast<long>(std::floor(std::sqrt(room) / s.d1)));
    }
    b = std::max(b, 0L);
    if (b <= e) lines.push_back({j, k2, b, e + 1, phase, weight});
  };
  for (long j = 0; j < s.L2; ++j) {
    if (j != s.L2 / 2) {
      add(j, j < s.L2 / 2 ? j : j - s.L2, s.phase2[j], 1);
    } else {
      add(j, -s.L2 / 2, s.phase2[j], 0.5);
      add(j, s.L2 / 2, std::conj(s.phase2[j]), 0.5);
    }
  }
  std::vector<std::size_t> offset(lines.size() + 1, 0);
  for (std::size_t i = 0; i < lines.size(); ++i)
    offset[i + 1] = offset[i] + static_cast<std::size_t>(lines[i].end - lines[i].begin);
  std::vector<SliceSample> out(offset.back());
  const long half = s.L1 / 2 + 1;
  parallel_for(static_cast<std::int64_t>(lines.size()), threads,
               [&](std::int64_t l0, std::int64_t l1) {
                 for (std::int64_t l = l0; l < l1; ++l) {
                   const Line& ln = lines[l];
                   const Vec3 base = static_cast<double>(ln.k2) * s.step2;
                   const std::complex<double> row_factor = ln.phase * (s.scale * ln.weight);
                   SliceSample* q = out.data() + offset[l];
                   for (long k1 = ln.begin; k1 < ln.end; ++k1, ++q) {
                     q->kappa = base + static_cast<double>(k1) * s.step1;
                     q->mirrored = q->kappa.x < 0;
                     if (q->mirrored) q->kappa = -q->kappa;
                     q->k1 = static_cast<int>(k1);
                     q->k2 = static_cast<int>(ln.k2);
                     q->index = static_cast<std::size_t>(ln.j * half + k1);
                     const double face = face_weight(s, q->kappa);
                     q->factor = row_factor * s.phase1[k1] * face;
                     q->weight = ln.weight * face;
                     // A half-slice sample and its mirror are two samples of the whole
                     // spectrum; the k1 = 0 line holds both of each pair already, the
                     // k1 = L1/2 line (the trapezoid's edge) half
                     q->density = q->weight * (k1 == 0 || k1 == s.L1 / 2 ? 0.5 : 1.0);
                   }
                 }
               });
  return out;
}

namespace {

template <typename T>
using SpreadFn = void (*)(SpectrumGrid<T>&, SpectrumGrid<T>*, const TapTables<T>&,
                          const SliceSample*, const std::complex<T>*, const T*, std::size_t, long,
                          long);

// The lanes a spread row of W taps (re, im interleaved) is stored with: the fewest of 4, 8 and
// 16 that hold them (2 WP for a width chosen at run time). Narrower than the tap tables' 2 WP
// for small widths: a row's vector touches one cache line or two, and its 64 bytes at an
// address 8-byte aligned straddle two lines 7 times in 8.
constexpr int spread_lanes(int W, int WP) {
  return W == 0 ? 2 * WP : W <= 2 ? 4 : W <= 4 ? 8 : 2 * WP;
}

// Each tap row of W x samples is one vector of spread_lanes reals (interleaved re, im; the
// lanes past W weigh 0 and add 0 to columns of the same row, inside its ghost and tail
// columns): the row's weights times the value, times the row's y and z weights, added in
// place. With `second`, the real `density[i]` is spread onto it with the same weights.
template <int W, typename T>
FVR_TARGET_CLONES void spread_w(SpectrumGrid<T>& G, SpectrumGrid<T>* second,
                                const TapTables<T>& taps, const SliceSample* samples,
                                const std::complex<T>* values, const T* density, std::size_t count,
                                long z0, long z1) {
  constexpr int WP = padded_width(W), L = spread_lanes(W, WP);
  using Taps = simd<T, 2 * WP>;
  using Row = simd<T, L>;
  const int w = taps_width<W>(taps);
  const long My = G.padded[1], Mz = G.padded[2];
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3 kappa = samples[i].kappa;
    long mz;
    const auto wz = tap_weights<WP>(taps.yz.data(), taps.degree, kappa.z * Mz, w, mz);
    long iz[WP];
    wrapped(w, mz < 0 ? mz + Mz : mz, Mz, iz);
    bool any = false;
    for (int t = 0; t < w; ++t) any |= iz[t] >= z0 && iz[t] < z1;
    if (!any) continue;
    long mx, my;
    const Taps all = tap_weights<2 * WP>(taps.x.data(), taps.degree, kappa.x * G.padded[0], w, mx);
    Row wxx;
    std::memcpy(&wxx, &all, sizeof wxx);
    const auto wy = tap_weights<WP>(taps.yz.data(), taps.degree, kappa.y * My, w, my);
    long iy[WP];
    wrapped(w, my < 0 ? my + My : my, My, iy);
    // (re, im) repeated, and (density, 0), across the row
    T pair[L], dens[L] = {};
    for (int l = 0; l < L / 2; ++l) {
      pair[2 * l] = values[i].real();
      pair[2 * l + 1] = values[i].imag();
      if (second) dens[2 * l] = density[i];
    }
    const Row v = load<Row>(pair) * wxx, r = load<Row>(dens) * wxx;
    for (int tz = 0; tz < w; ++tz) {
      if (iz[tz] < z0 || iz[tz] >= z1) continue;
      for (int ty = 0; ty < w; ++ty) {
        const T weight = wz[tz] * wy[ty];
        T* p = reinterpret_cast<T*>(G.at(mx, iy[ty], iz[tz]));
        store(p, load<Row>(p) + weight * v);
        if (second) {
          T* q = reinterpret_cast<T*>(second->at(mx, iy[ty], iz[tz]));
          store(q, load<Row>(q) + weight * r);
        }
      }
    }
  }
}

template <typename T>
SpreadFn<T> spread_function(int width) {
  return dispatch_resampler_width(width,
                                  [](auto w) -> SpreadFn<T> { return &spread_w<w.value, T>; });
}

}  // namespace

template <typename T>
void spread(SpectrumGrid<T>& grid, const Kernel& kernel, const std::vector<SliceSample>& samples,
            const std::complex<T>* values, long z0, long z1, SpectrumGrid<T>* second,
            const T* density) {
  const TapTables<T> taps(kernel);
  spread_function<T>(kernel.width())(grid, second, taps, samples.data(), values, density,
                                     samples.size(), z0, z1);
}

namespace {

template <int W, typename T>
FVR_TARGET_CLONES void gather_w(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                const SliceSample* samples, std::complex<T>* out,
                                std::int64_t begin, std::int64_t end) {
  for (std::int64_t i = begin; i < end; ++i) out[i] = interpolate_w<W>(G, taps, samples[i].kappa);
}

}  // namespace

template <typename T>
void gather(const SpectrumGrid<T>& grid, const Kernel& kernel,
            const std::vector<SliceSample>& samples, std::complex<T>* out, int threads) {
  const TapTables<T> taps(kernel);
  using Fn = void (*)(const SpectrumGrid<T>&, const TapTables<T>&, const SliceSample*,
                      std::complex<T>*, std::int64_t, std::int64_t);
  const Fn fn =
      dispatch_resampler_width(kernel.width(), [](auto w) -> Fn { return &gather_w<w.value, T>; });
  parallel_for(
      static_cast<std::int64_t>(samples.size()), threads,
      [&](std::int64_t i0, std::int64_t i1) { fn(grid, taps, samples.data(), out, i0, i1); });
}

template <typename T>
void fold_ghosts(SpectrumGrid<T>& G, int threads, bool conjugate) {
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2];
  const auto c = [conjugate](std::complex<T> v) { return conjugate ? std::conj(v) : v; };
  // Row (y, z)'s ghosts copy row (-y, -z): each row is the target of exactly one other row
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        const long ym = (My - y) % My, zm = (Mz - z) % Mz;
        std::complex<T>* mirror = G.at(0, ym, zm);
        std::complex<T>* row = G.at(0, y, z);
        for (long x = 1; x <= G.ghost; ++x) {
          mirror[x] += c(row[-x]);
          mirror[Mx / 2 - x] += c(row[Mx / 2 + x]);
        }
      }
  });
}

#define FVR_SPREAD(T)                                                                          \
  template void spread(SpectrumGrid<T>&, const Kernel&, const std::vector<SliceSample>&,       \
                       const std::complex<T>*, long, long, SpectrumGrid<T>*, const T*);        \
  template void gather(const SpectrumGrid<T>&, const Kernel&, const std::vector<SliceSample>&, \
                       std::complex<T>*, int);                                                 \
  template void fold_ghosts(SpectrumGrid<T>&, int, bool);
FVR_FOR_EACH_PRECISION(FVR_SPREAD)
#undef FVR_SPREAD

}  // namespace fvr::detail
