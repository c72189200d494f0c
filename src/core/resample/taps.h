// The kernel's tap weights on the resampler's hot path: polynomial tables in the working
// precision, all taps of a sample at once, periodic tap indices. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include "fvr/geometry.h"
#include "fvr/kernel.h"
#include "util/simd.h"

namespace fvr::detail {

// Widest kernel the resamplers take (Kernel's widest).
constexpr int kMaxWidth = 16;

// Taps per axis rounded up to whole vectors: the extra taps have weight 0. A resampler compiled
// for width 0 takes the kernel's width at run time (width_dispatch.h), 9 or 11 to kMaxWidth:
// its vectors are those of kMaxWidth.
constexpr int padded_width(int w) {
  return w == 0 ? padded_width(kMaxWidth) : (w + 7) / 8 * 8;
}

// Lanes of the packed tap weights of a width compiled one by one (W > 0): the x, y and z taps
// side by side (3 W lanes) and at least one lane that is zero, rounded up to a power of two.
constexpr int packed_lanes(int w) {
  int n = 1;
  while (n < 3 * w + 1) n *= 2;
  return n;
}

// Lanes per power in TapTables::packed: the packed lanes of the widest width compiled one by one
// (width_dispatch.h checks it).
constexpr int kPackedStride = 32;

// The kernel's tap polynomials in the working precision T, by power, taps padded to whole
// vectors; `x` holds every tap twice (interleaved re, im) to weight complex samples directly.
// `dyz` and `dx` are the same for the weights' derivatives d/du (degree `ddegree`), for the
// gathers of a spectrum's derivative (depth cueing).
template <typename T>
struct TapTables {
  int width = 0, degree = 0, ddegree = 0;
  // `packed`: per power, the coefficients of taps 0 .. w-1 at lanes 0, w and 2 w (x, y, z),
  // kPackedStride lanes, zero elsewhere; empty for widths wider than it holds.
  std::vector<T> yz, x, dyz, dx, packed;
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
    // The three axes' taps side by side (packed_tap_weights), for the widths compiled one by one
    if (3 * w + 1 <= kPackedStride) {
      packed.assign(static_cast<std::size_t>(degree + 1) * kPackedStride, T(0));
      for (int p = 0; p <= degree; ++p)
        for (int a = 0; a < 3; ++a)
          for (int t = 0; t < w; ++t)
            packed[p * kPackedStride + a * w + t] = static_cast<T>(poly.by_power[p * w + t]);
    }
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

// The first tap m0 = ceil(u - width/2) of a sample at grid coordinate u, and the argument s in
// [-1, 1] of the tap polynomials there (Kernel::taps).
[[gnu::always_inline]] inline double tap_argument(double u, int width, long& m0) {
  m0 = static_cast<long>(std::ceil(u - 0.5 * width));
  return 2 * (u - static_cast<double>(m0) - (0.5 * width - 1)) - 1;
}

// The highest degree estrin evaluates.
constexpr int kEstrinDegree = 15;
static_assert(kEstrinDegree < 16, "estrin's powers reach s^8");

// The polynomial sum_{p <= D} c(First + p) s^p by Estrin's scheme: its terms below s^k plus s^k
// times the rest, k the largest power of two <= D, each half the same way; powers[i] = s^(2^i).
// The chain is about log2 D multiply-adds deep instead of Horner's D, with a few more of them.
template <int First, int D, typename V, typename C>
[[gnu::always_inline]] inline V estrin(const C& c, const V (&powers)[4]) {
  static_assert(D >= 0 && D <= kEstrinDegree);
  if constexpr (D == 0) {
    return c(First);
  } else {
    constexpr int k = std::bit_floor(static_cast<unsigned>(D)),
                  m = std::countr_zero(static_cast<unsigned>(k));
    return estrin<First, k - 1>(c, powers) + estrin<First + k, D - k>(c, powers) * powers[m];
  }
}

// The polynomial sum_{p <= degree} c_p s^p lane by lane, its coefficient vectors c_p at
// coef + p * stride: Estrin's scheme at degrees 8 and 12 (the float and double fits of the
// default kernels; each degree compiled is code at every call site, and all sixteen doubled
// the resamplers' compile time), Horner's at the others. The vector paths' tap weights all
// come from here (the gathers in passes and one by one, the spread, the Hartley gathers), so
// that they weigh with the same numbers; Kernel::taps is the scalar double reference.
template <typename V, typename T>
[[gnu::always_inline]] inline V polynomial(const T* coef, long stride, int degree, V s) {
  const auto c = [ coef, stride ](int p) __attribute__((always_inline)) {
    return load<V>(coef + p * stride);
  };
  if (degree == 8) {
    const V s2 = s * s, s4 = s2 * s2;
    const V powers[4] = {s, s2, s4, s4 * s4};
    return estrin<0, 8>(c, powers);
  }
  if (degree == 12) {
    const V s2 = s * s, s4 = s2 * s2;
    const V powers[4] = {s, s2, s4, s4 * s4};
    return estrin<0, 12>(c, powers);
  }
  V w = c(degree);
#pragma GCC unroll 16
  for (int p = degree - 1; p >= 0; --p) w = w * s + c(p);
  return w;
}

// Tap weights of a kernel of `width` taps at grid coordinate u, all taps at once (polynomial,
// over coefficient vectors of N lanes, one per power); returns the first tap m0 (see
// Kernel::taps).
template <int N, typename T>
[[gnu::always_inline]] inline simd<T, N> tap_weights(const T* coef, int degree, double u, int width,
                                                     long& m0) {
  const T s = static_cast<T>(tap_argument(u, width, m0));
  return polynomial(coef, N, degree, simd<T, N>{} + s);
}

// The tap weights of all three axes from each axis's polynomial argument s (tap_weights's s),
// one polynomial (a resampler compiled for width W > 0): lanes a W + t hold axis a's tap t, the
// lanes from 3 W are zero.
template <int W, typename T>
[[gnu::always_inline]] inline simd<T, packed_lanes(W)> packed_taps_at(const TapTables<T>& taps,
                                                                      T sx, T sy, T sz) {
  static_assert(W > 0 && packed_lanes(W) <= kPackedStride);
  constexpr int N = packed_lanes(W);
  // Each axis's s across its W lanes, zero beyond
  const auto lanes = [](int a) __attribute__((always_inline)) {
    return [a]<int... I>(std::integer_sequence<int, I...>) __attribute__((always_inline)) {
      return simd<T, N>{(I / W == a ? T(1) : T(0))...};
    }
    (std::make_integer_sequence<int, N>{});
  };
  const simd<T, N> s = sx * lanes(0) + sy * lanes(1) + sz * lanes(2);
  return polynomial(taps.packed.data(), kPackedStride, taps.degree, s);
}

// The packed tap weights (packed_taps_at) at grid coordinates u = (ux, uy, uz); m0 receives each
// axis's first tap (see tap_weights).
template <int W, typename T>
[[gnu::always_inline]] inline simd<T, packed_lanes(W)> packed_tap_weights(const TapTables<T>& taps,
                                                                          const double (&u)[3],
                                                                          long (&m0)[3]) {
  T s3[3];
  for (int a = 0; a < 3; ++a) s3[a] = static_cast<T>(tap_argument(u[a], W, m0[a]));
  return packed_taps_at<W>(taps, s3[0], s3[1], s3[2]);
}

// Axis a's taps (lanes 0 .. W-1, zero beyond) of packed tap weights, in a vector of L lanes.
template <int W, int L, int A, typename V>
[[gnu::always_inline]] inline auto axis_taps(V packed) {
  constexpr int N = packed_lanes(W);
  return [&]<int... I>(std::integer_sequence<int, I...>) __attribute__((always_inline)) {
    return __builtin_shufflevector(packed, packed, (I < W ? A * W + I : N - 1)...);
  }
  (std::make_integer_sequence<int, L>{});
}

// Axis a's taps of packed tap weights in reverse order (tap W-1-t in lane t < W, zero beyond): the
// weights of the reflected taps (the kernels are even).
template <int W, int L, int A, typename V>
[[gnu::always_inline]] inline auto reversed_axis_taps(V packed) {
  constexpr int N = packed_lanes(W);
  return [&]<int... I>(std::integer_sequence<int, I...>) __attribute__((always_inline)) {
    return __builtin_shufflevector(packed, packed, (I < W ? A * W + W - 1 - I : N - 1)...);
  }
  (std::make_integer_sequence<int, L>{});
}

// The x taps of packed tap weights, each twice (for interleaved re, im), in L lanes.
template <int W, int L, typename V>
[[gnu::always_inline]] inline auto interleaved_x_taps(V packed) {
  constexpr int N = packed_lanes(W);
  return [&]<int... I>(std::integer_sequence<int, I...>) __attribute__((always_inline)) {
    return __builtin_shufflevector(packed, packed, (I / 2 < W ? I / 2 : N - 1)...);
  }
  (std::make_integer_sequence<int, L>{});
}

// The grid coordinates of the samples kappa_i = base + (k0 + i) step, i < n <= Chunk (Chunk a
// multiple of 8), of a resampler compiled for W > 0, eight at a time (vectors of doubles): each
// flipped to kappa_x >= 0 where it is negative (flip[i]), then per axis a its first tap
// first[a][i] and the argument s[a][i] of its tap polynomials (tap_argument, in vectors).
template <int W, typename T, int Chunk>
[[gnu::always_inline]] inline void run_taps(const std::array<long, 3>& padded, Vec3 base, Vec3 step,
                                            long k0, long n, T (&s)[3][Chunk],
                                            int (&first)[3][Chunk], bool* flip) {
  static_assert(Chunk % 8 == 0);
  using D = simd<double, 8>;
  using I = simd<int, 8>;
  const double b[3] = {base.x, base.y, base.z}, d[3] = {step.x, step.y, step.z};
  for (long g = 0; g < n; g += 8) {
    const D k = static_cast<double>(k0 + g) + D{0, 1, 2, 3, 4, 5, 6, 7};
    const auto negative = b[0] + k * d[0] < 0;  // lanes all ones (-1) where kappa_x < 0
    const D sign = 1 + 2 * __builtin_convertvector(negative, D);
    for (int i = 0; i < 8; ++i) flip[g + i] = sign[i] < 0;
    for (int a = 0; a < 3; ++a) {
      const D kappa = (b[a] + k * d[a]) * sign;
      const D u = kappa * static_cast<double>(padded[a]), v = u - 0.5 * W;
      // ceil(v): its truncation, plus one where that is below it
      I m = __builtin_convertvector(v, I);
      m -= __builtin_convertvector(__builtin_convertvector(m, D) < v, I);
      const D arg = 2 * (u - __builtin_convertvector(m, D) - (0.5 * W - 1)) - 1;
      store(&s[a][g], __builtin_convertvector(arg, simd<T, 8>));
      store(&first[a][g], m);
    }
  }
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
