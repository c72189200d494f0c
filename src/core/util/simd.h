// Fixed-size SIMD vectors and the few operations the resampler builds on them. Internal.
#pragma once

#include <complex>
#include <cstring>
#include <type_traits>

namespace fvr::detail {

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

template <typename V>
[[gnu::always_inline]] inline void store(void* p, V v) {
  std::memcpy(p, &v, sizeof v);
}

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

}  // namespace fvr::detail

// Compiled for AVX-512 and AVX2+FMA as well as the baseline, chosen at load time by the CPU.
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define FVR_TARGET_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define FVR_TARGET_CLONES
#endif
