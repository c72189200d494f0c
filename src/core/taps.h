// The kernel's tap weights on the resampler's hot path: polynomial tables in the working
// precision, all taps of a sample at once, periodic tap indices. Internal.
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "fvr/kernel.h"
#include "simd.h"

namespace fvr::detail {

// Widest kernel the resamplers take (Kernel's widest).
constexpr int kMaxWidth = 16;

// Taps per axis rounded up to whole vectors: the extra taps have weight 0. A resampler compiled
// for width 0 takes the kernel's width at run time (width_dispatch.h), 9 or 11 to kMaxWidth:
// its vectors are those of kMaxWidth.
constexpr int padded_width(int w) {
  return w == 0 ? padded_width(kMaxWidth) : (w + 7) / 8 * 8;
}

// The kernel's tap polynomials in the working precision T, by power, taps padded to whole
// vectors; `x` holds every tap twice (interleaved re, im) to weight complex samples directly.
// `dyz` and `dx` are the same for the weights' derivatives d/du (degree `ddegree`), for the
// gathers of a spectrum's derivative (depth cueing).
template <typename T>
struct TapTables {
  int width = 0, degree = 0, ddegree = 0;
  std::vector<T> yz, x, dyz, dx;
  TapTables(const Kernel& kernel) {
    const auto& poly = kernel.polynomials(std::is_same_v<T, float>);
    const int w = kernel.width(), wp = padded_width(w);
    width = w;
    degree = poly.degree;
    ddegree = std::max(0, degree - 1);
    const auto fill = [&](std::vector<T>& by_power, std::vector<T>& twice, int deg, auto coef) {
      by_power.assign(static_cast<std::size_t>(deg + 1) * wp, T(0));
      twice.assign(2 * by_power.size(), T(0));
      for (int p = 0; p <= deg; ++p)
        for (int t = 0; t < w; ++t) {
          const T c = static_cast<T>(coef(p, t));
          by_power[p * wp + t] = c;
          twice[2 * (p * wp + t)] = twice[2 * (p * wp + t) + 1] = c;
        }
    };
    fill(yz, x, degree, [&](int p, int t) { return poly.by_power[p * w + t]; });
    // The weights are polynomials in s = 2 (u - m0 - (W/2 - 1)) - 1: d/du = 2 d/ds
    fill(dyz, dx, ddegree, [&](int p, int t) {
      return p < degree ? 2.0 * (p + 1) * poly.by_power[(p + 1) * w + t] : 0.0;
    });
  }
};

// The width a resampler compiled for W runs at: W, or for W = 0 the kernel's.
template <int W, typename T>
[[gnu::always_inline]] inline int taps_width(const TapTables<T>& taps) {
  if constexpr (W == 0)
    return taps.width;
  else
    return W;
}

// Tap weights of a kernel of `width` taps at grid coordinate u, all taps at once: Horner over
// coefficient vectors (one per power, N lanes); returns the first tap m0 (see Kernel::taps).
template <int N, typename T>
[[gnu::always_inline]] inline simd<T, N> tap_weights(const T* coef, int degree, double u, int width,
                                                     long& m0) {
  m0 = static_cast<long>(std::ceil(u - 0.5 * width));
  const T s = static_cast<T>(2 * (u - static_cast<double>(m0) - (0.5 * width - 1)) - 1);
  auto w = load<simd<T, N>>(coef + degree * N);
#pragma GCC unroll 16
  for (int p = degree - 1; p >= 0; --p) w = w * s + load<simd<T, N>>(coef + p * N);
  return w;
}

// Indices m0 .. m0 + width - 1 wrapped into [0, M); m0 is within M/2 + width of 0
// (|kappa| <= 1/2) and M > 2 width, so one conditional add or subtract suffices (no division).
[[gnu::always_inline]] inline void wrapped(int width, long m0, long M, long* idx) {
  for (int t = 0; t < width; ++t) {
    const long m = m0 + t;
    idx[t] = m < 0 ? m + M : (m >= M ? m - M : m);
  }
}

// Sum of a kernel's taps at a sample position (the same at every position to the kernel's
// accuracy; averaged over a few).
inline double tap_sum(const Kernel& kernel) {
  double total = 0, w[16];
  constexpr int n = 16;
  for (int i = 0; i < n; ++i) {
    kernel.taps((i + 0.5) / n, w);
    for (int t = 0; t < kernel.width(); ++t) total += w[t];
  }
  return total / n;
}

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

}  // namespace fvr::detail
