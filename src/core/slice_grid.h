// The slice grid of one view and the SIMD building blocks of resampling, shared by the Fourier
// (slice.cpp) and Hartley (hartley.cpp) paths. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "check.h"
#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/kernel.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "spectrum_grid.h"

namespace fvr::detail {

constexpr double kTwoPi = 2 * std::numbers::pi;

// The 2-D frequency grid of one view: frequencies k_i / (L_i ps) along the image axes
// e1 = right, e2 = -up (so that increasing k2 goes down the rows).
struct SliceGrid {
  int L1 = 0, L2 = 0;  // transform size (the image's period, in pixels)
  Vec3 step1, step2;   // index-frequency (cycles per voxel) per unit k1, k2
  std::vector<std::complex<double>> phase1, phase2;  // centring phase per k1, per row
  double scale = 1;                                  // voxel volume x frequency cell
  std::array<bool, 3> halve_face{};                  // Nyquist faces sampled twice on this grid
  // Filtering and progressive refinement (ProjectOptions): samples with |k1| > k1_limit or
  // |k2| > k2_limit are zero; the others are weighted by taper1[k1] taper2[j] H(|eta|).
  double d1 = 0, d2 = 0;  // frequency step along each image axis
  long k1_limit = 0, k2_limit = 0;
  bool weighted = false;
  FrequencyFilter filter;
  std::vector<double> taper1, taper2;
  // Energy thresholding: skip samples in bricks with energy <= energy_level; per row, count
  // the samples taken and skipped and add up the bound of what was skipped.
  const EnergyMap* energy = nullptr;
  float energy_level = -1;
  double kernel_l1_cubed = 1;
  std::vector<long>* sampled = nullptr;
  std::vector<long>* skipped = nullptr;
  std::vector<double>* skipped_bound = nullptr;
};

// Transform size (pixels) of one image axis. The 2-D transform folds the projection with its
// period, and the band-limited projection has slowly decaying tails (docs/math.md, "The
// period"): the copies of the projection's support [lo, hi] shifted by the period must miss
// the image [-0.5, size - 0.5] by `margin` pixels, and the period is at least `factor_extent`
// (twice the volume's largest side: the paper's twice-dense slice, section 5.2.1). Returned
// as a double, before rounding to an FFT size, so that the caller can check what it costs
// before anything is allocated.
inline double period_needed(double lo, double hi, int size, double factor_extent, double margin) {
  return std::max(
      {static_cast<double>(size), factor_extent, size - 0.5 - lo + margin, hi + 0.5 + margin});
}

// Largest period (pixels) of a slice axis: beyond it no slice fits in any memory.
constexpr double kMaxPeriod = 1 << 28;

// Estimated fold error of a view's image (relative max), from the largest slice sample on the
// boundary of the integration region relative to the sample at 0 (`boundary`), the
// projection's integral f0 (= F(0)), its peak, the volume's largest side and the period:
// fold ~ C boundary f0 / (peak side^2) (side / period)^2. C = 70 bounds what was measured
// against the independent reference on every shared volume (docs/accuracy.md) with a margin.
inline double fold_estimate(double boundary, double f0, double peak, double side, double period) {
  if (!(peak > 0) || !(side > 0)) return 0;
  const double q = period / side;
  return 70 * boundary * f0 / (peak * side * side) / (q * q);
}

inline std::string format_count(double n) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", n);
  return b;
}

// Periods {L1, L2} of a view's slice along right and down, as doubles (see period_needed).
inline std::array<double, 2> slice_period_needed(const VolumeGeometry& geom, const View& view,
                                                 double factor) {
  const double ps = view.pixel_spacing;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 origin_pixel = view.pixel_center(0, 0);
  const Vec3 box_centre = geom.center();
  const double side = largest_side(geom);
  const auto axis = [&](Vec3 e, int size) {
    const double c = dot(e, box_centre - origin_pixel) / ps;
    const double h = geom.projected_half_extent(e) / ps;
    return period_needed(c - h, c + h, size, factor * side / ps,
                         std::max(2.0, (factor - 1) * side / ps));
  };
  return {axis(e1, view.width), axis(e2, view.height)};
}

// The FFT sizes of those periods; throws fvr::Error when they are beyond any memory.
inline std::array<int, 2> slice_period(const std::array<double, 2>& need) {
  std::array<int, 2> L{};
  for (int i = 0; i < 2; ++i) {
    if (!(need[i] <= kMaxPeriod))
      throw MemoryError("the slice of this view would need a period of " + format_count(need[i]) +
                        " pixels; use a larger pixel spacing");
    L[i] = static_cast<int>(fft_size(static_cast<std::int64_t>(std::ceil(need[i] - 1e-9))));
  }
  return L;
}

// Checks what a projection request asks for in itself (size, pixel spacing, options).
inline void check_request(const View& view, const ProjectOptions& opt) {
  if (view.width <= 0 || view.height <= 0) throw UsageError("image size must be at least 1x1");
  if (!(view.pixel_spacing > 0) || !std::isfinite(view.pixel_spacing))
    throw UsageError("pixel spacing must be positive");
  if (opt.level < 0 || opt.level > 8) throw UsageError("level must be between 0 and 8");
  if (!(opt.energy_threshold >= 0 && opt.energy_threshold < 1))
    throw UsageError("energy threshold must be in [0, 1)");
}

// Bytes of a view's tables besides the slice itself: phases, tapers, statistics, the image.
inline double slice_table_bytes(const std::array<int, 2>& L, const View& view) {
  const double lines = L[0] / 2 + 1.0 + L[1];
  return lines * (sizeof(std::complex<double>) + sizeof(double)) + L[1] * 3.0 * sizeof(double) +
         static_cast<double>(view.width) * view.height * sizeof(float);
}

// Index frequency (cycles per voxel) of a world frequency: kappa = diag(spacing) D^T eta.
inline Vec3 index_frequency(const VolumeGeometry& geom, Vec3 eta) {
  const Vec3 t = geom.direction.transposed() * eta;
  return {t.x * geom.spacing.x, t.y * geom.spacing.y, t.z * geom.spacing.z};
}

// World volume of one voxel, |det D| s_x s_y s_z.
inline double voxel_volume(const VolumeGeometry& geom) {
  const Mat3& D = geom.direction;
  return std::abs(dot(D.column(0), cross(D.column(1), D.column(2)))) * geom.spacing.x *
         geom.spacing.y * geom.spacing.z;
}

// World position of the centre voxel c the spectra are phase-centred on.
inline Vec3 centre_world(const VolumeGeometry& geom, const std::array<long, 3>& centre) {
  return geom.world({static_cast<double>(centre[0]), static_cast<double>(centre[1]),
                     static_cast<double>(centre[2])});
}

inline SliceGrid make_slice_grid(const VolumeGeometry& geom, const std::array<long, 3>& centre,
                                 const View& view, const std::array<int, 2>& period) {
  SliceGrid s;
  const double ps = view.pixel_spacing;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 origin_pixel = view.pixel_center(0, 0);
  s.L1 = period[0];
  s.L2 = period[1];
  const double d1 = 1.0 / (s.L1 * ps), d2 = 1.0 / (s.L2 * ps);

  // World frequency eta maps to index frequency kappa = diag(spacing) D^T eta
  s.step1 = index_frequency(geom, d1 * e1);
  s.step2 = index_frequency(geom, d2 * e2);
  s.d1 = d1;
  s.d2 = d2;
  s.k1_limit = s.L1 / 2;
  s.k2_limit = s.L2 / 2;

  // Phase that moves the transform's origin from the centre voxel to pixel (0, 0)
  const Vec3 r = origin_pixel - centre_world(geom, centre);
  s.phase1.resize(s.L1 / 2 + 1);
  for (int k = 0; k <= s.L1 / 2; ++k) s.phase1[k] = std::polar(1.0, kTwoPi * k * d1 * dot(e1, r));
  s.phase2.resize(s.L2);
  for (int j = 0; j < s.L2; ++j) {
    const int k = j < s.L2 / 2 ? j : j - s.L2;
    s.phase2[j] = std::polar(1.0, kTwoPi * k * d2 * dot(e2, r));
  }
  const Mat3& D = geom.direction;
  s.scale = voxel_volume(geom) * d1 * d2;

  // A Nyquist face of the volume whose opposite face is another bin of this grid: both
  // samples stand for the same frequency, so each is counted half.
  const Mat3 dual = inverse(D).transposed();
  for (int a = 0; a < 3; ++a) {
    const Vec3 eta = (1.0 / geom.spacing[a]) * dual.column(a);  // kappa_a += 1
    if (std::abs(dot(eta, view.direction)) > 1e-6 * norm(eta)) continue;
    const double p1 = dot(eta, e1) / d1, p2 = dot(eta, e2) / d2;
    const auto is_int = [](double p) { return std::abs(p - std::round(p)) < 1e-6; };
    if (!is_int(p1) || !is_int(p2)) continue;
    const long q1 = std::lround(p1), q2 = std::lround(p2);
    s.halve_face[a] = !(q1 % s.L1 == 0 && q2 % s.L2 == 0);
  }
  return s;
}

// Range of k1 in [0, kmax] for which base + k1 step stays inside the Nyquist box |kappa| <= 1/2
// (empty: first > second). The bounds are clamped to [0, kmax] before they become integers: a
// step component that is zero but for rounding (1e-17) puts them far beyond any integer.
inline std::pair<long, long> inside_box(Vec3 base, Vec3 step, long kmax) {
  double lo = 0, hi = static_cast<double>(kmax);
  const double lim = 0.5 + 1e-6;  // faces hit to the precision of the geometry
  for (int a = 0; a < 3; ++a) {
    if (step[a] == 0) {
      if (!(std::abs(base[a]) <= lim)) return {1, 0};
      continue;
    }
    double t0 = (-lim - base[a]) / step[a], t1 = (lim - base[a]) / step[a];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
  }
  if (!(lo <= hi)) return {1, 0};
  return {static_cast<long>(std::ceil(lo)), static_cast<long>(std::floor(hi))};
}

// The index frequencies of a run of samples along a row lie between its two ends (the row is a
// line and the box convex): checks both ends against the box. Once per run, never per sample.
inline void check_run_in_box(Vec3 first, Vec3 last) {
  for (int a = 0; a < 3; ++a)
    FVR_CHECK(std::abs(first[a]) <= 0.5 + 2e-6 && std::abs(last[a]) <= 0.5 + 2e-6,
              "slice sample outside the Nyquist box: axis " << a << ", kappa " << first[a] << " .. "
                                                            << last[a]);
}

// Taps per axis rounded up to whole vectors: the extra taps have weight 0.
constexpr int padded_width(int w) {
  return (w + 7) / 8 * 8;
}

// Fixed-size SIMD vectors (GCC vector extensions: the compiler maps them to the widest
// registers of each target clone).
template <typename T, int N>
struct Simd {
  typedef T type __attribute__((vector_size(N * sizeof(T))));
};
template <typename T, int N>
using simd = typename Simd<T, N>::type;

template <typename V>
[[gnu::always_inline]] inline V load(const void* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// The kernel's tap polynomials in the working precision T, by power, taps padded to whole
// vectors; `x` holds every tap twice (interleaved re, im) to weight complex samples directly.
template <typename T>
struct TapTables {
  int degree = 0;
  std::vector<T> yz, x;
  TapTables(const Kernel& kernel) {
    const auto& poly = kernel.polynomials(std::is_same_v<T, float>);
    const int w = kernel.width(), wp = padded_width(w);
    degree = poly.degree;
    yz.assign(static_cast<std::size_t>(degree + 1) * wp, T(0));
    x.assign(2 * yz.size(), T(0));
    for (int p = 0; p <= degree; ++p)
      for (int t = 0; t < w; ++t) {
        const T c = static_cast<T>(poly.by_power[p * w + t]);
        yz[p * wp + t] = c;
        x[2 * (p * wp + t)] = x[2 * (p * wp + t) + 1] = c;
      }
  }
};

// (sum of even lanes, sum of odd lanes) of a vector of 2^k lanes, by halving.
template <typename V>
[[gnu::always_inline]] inline auto sum_pairs(V v) {
  using T = std::remove_reference_t<decltype(v[0])>;
  constexpr int n = sizeof(V) / sizeof(T);
  if constexpr (n == 2) {
    return std::complex<T>(v[0], v[1]);
  } else {
    using H = simd<T, n / 2>;
    H lo, hi;
    std::memcpy(&lo, &v, sizeof lo);
    std::memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
    return sum_pairs(lo + hi);
  }
}

// a * b without the NaN and infinity recovery of std::complex's operator* (a library call).
template <typename T>
[[gnu::always_inline]] inline std::complex<T> multiply(std::complex<T> a, std::complex<T> b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

// Tap weights of a kernel at grid coordinate u, all taps at once: Horner over coefficient
// vectors (one per power, N lanes); returns the first tap m0 (see Kernel::taps).
template <int W, int N, typename T>
[[gnu::always_inline]] inline simd<T, N> tap_weights(const T* coef, int degree, double u,
                                                     long& m0) {
  m0 = static_cast<long>(std::ceil(u - 0.5 * W));
  const T s = static_cast<T>(2 * (u - static_cast<double>(m0) - (0.5 * W - 1)) - 1);
  auto w = load<simd<T, N>>(coef + degree * N);
#pragma GCC unroll 16
  for (int p = degree - 1; p >= 0; --p) w = w * s + load<simd<T, N>>(coef + p * N);
  return w;
}

// Indices m0 .. m0 + W - 1 wrapped into [0, M); m0 is within M/2 + W of 0 (|kappa| <= 1/2)
// and M > 2W, so one conditional add or subtract suffices (no division).
template <int W>
[[gnu::always_inline]] inline void wrapped(long m0, long M, long* idx) {
  for (int t = 0; t < W; ++t) {
    const long m = m0 + t;
    idx[t] = m < 0 ? m + M : (m >= M ? m - M : m);
  }
}

// Kernel-weighted sum of the grid around index frequency kappa (kappa_x >= 0): the W x W rows
// of WP consecutive x samples are accumulated as one vector of 2 WP reals, then weighted along
// x by the interleaved x weights (coef_x holds each tap's coefficients twice, for re and im).
template <int W, typename T, int WP = padded_width(W)>
[[gnu::always_inline]] inline std::complex<T> interpolate_w(const SpectrumGrid<T>& G,
                                                            const TapTables<T>& taps, Vec3 kappa) {
  const int degree = taps.degree;
  const T* coef = taps.yz.data();
  const T* coef_x = taps.x.data();
  using Acc = simd<T, 2 * WP>;
  long mx, my, mz;
  const auto wxx = tap_weights<W, 2 * WP>(coef_x, degree, kappa.x * G.padded[0], mx);
  const auto wy = tap_weights<W, WP>(coef, degree, kappa.y * G.padded[1], my);
  const auto wz = tap_weights<W, WP>(coef, degree, kappa.z * G.padded[2], mz);
  Acc acc = {};
  const std::complex<T>* base = G.data.data() + G.ghost + mx;
  const long My = G.padded[1], Mz = G.padded[2], row = G.row, plane = My * row;
  my = my < 0 ? my + My : my;
  mz = mz < 0 ? mz + Mz : mz;
  if (my + W <= My && mz + W <= Mz) {
    // Taps contiguous in y and z (all but a sliver of samples): constant strides
    const std::complex<T>* pz = base + mz * plane + my * row;
    for (int tz = 0; tz < W; ++tz, pz += plane) {
      const std::complex<T>* p = pz;
      Acc inner = wy[0] * load<Acc>(p);
      for (int ty = 1; ty < W; ++ty) inner += wy[ty] * load<Acc>(p += row);
      acc += wz[tz] * inner;
    }
  } else {
    long iy[W], iz[W];
    wrapped<W>(my, My, iy);
    wrapped<W>(mz, Mz, iz);
    for (int tz = 0; tz < W; ++tz)
      for (int ty = 0; ty < W; ++ty)
        acc += (wz[tz] * wy[ty]) * load<Acc>(base + iz[tz] * plane + iy[ty] * row);
  }
  acc *= wxx;
  return sum_pairs(acc);
}

// Asks for the rows a later sample will gather (the access pattern, W x W short rows jumping
// between planes, is one the hardware prefetchers do not follow).
template <int W, typename T>
[[gnu::always_inline]] inline void prefetch_taps(const SpectrumGrid<T>& G, Vec3 kappa) {
  if (kappa.x < 0) kappa = -kappa;
  const long mx = static_cast<long>(std::ceil(kappa.x * G.padded[0] - 0.5 * W));
  long my = static_cast<long>(std::ceil(kappa.y * G.padded[1] - 0.5 * W));
  long mz = static_cast<long>(std::ceil(kappa.z * G.padded[2] - 0.5 * W));
  const long My = G.padded[1], Mz = G.padded[2];
  my = my < 0 ? my + My : my;
  mz = mz < 0 ? mz + Mz : mz;
  if (my + W > My || mz + W > Mz) return;
  const char* p =
      reinterpret_cast<const char*>(G.data.data() + G.ghost + mx + mz * My * G.row + my * G.row);
  for (int tz = 0; tz < W; ++tz)
    for (int ty = 0; ty < W; ++ty) {
      const char* r =
          p + (tz * My * G.row + ty * G.row) * static_cast<long>(sizeof(std::complex<T>));
      __builtin_prefetch(r);
      __builtin_prefetch(r + 63);
    }
}

// Compiled for AVX-512 and AVX2+FMA as well as the baseline, chosen at load time by the CPU.
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define FVR_TARGET_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define FVR_TARGET_CLONES
#endif

// Largest sum of |tap weights| of a kernel over the sample positions (its L1 norm per axis).
inline double kernel_l1(const Kernel& kernel) {
  double worst = 0, w[16];
  for (int i = 0; i <= 200; ++i) {
    kernel.taps(i / 200.0, w);
    double sum = 0;
    for (int t = 0; t < kernel.width(); ++t) sum += std::abs(w[t]);
    worst = std::max(worst, sum);
  }
  return worst;
}

// Applies ProjectOptions to a slice grid: the level's band limit and taper, and the filter.
inline void apply_options(SliceGrid& s, const ProjectOptions& opt, double ps) {
  s.filter = opt.filter;
  s.weighted = opt.filter.active() || opt.level > 0;
  if (!s.weighted) return;
  const double band = 1.0 / (2 * ps * std::ldexp(1.0, opt.level));  // half-width of the core
  s.taper1.resize(s.L1 / 2 + 1);
  s.taper2.resize(s.L2);
  for (long k = 0; k <= s.L1 / 2; ++k)
    s.taper1[k] = opt.level > 0 ? level_taper(k * s.d1 / band) : 1.0;
  for (long j = 0; j < s.L2; ++j) {
    const long k = j < s.L2 / 2 ? j : j - s.L2;
    s.taper2[j] = opt.level > 0 ? level_taper(k * s.d2 / band) : 1.0;
  }
  if (opt.level > 0) {
    s.k1_limit = std::min<long>(s.k1_limit, static_cast<long>(std::floor(band / s.d1)));
    s.k2_limit = std::min<long>(s.k2_limit, static_cast<long>(std::floor(band / s.d2)));
  }
}

}  // namespace fvr::detail
