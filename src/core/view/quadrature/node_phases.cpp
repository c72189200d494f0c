// Compiled with -ffast-math (CMakeLists.txt), under which glibc declares the vector variants
// of cos and sin (libmvec, within 4 ulp) that the loops below call: one scalar sincos per node
// was a tenth of a view (bench/results/design-choices.txt). Nothing else lives in this file,
// so the flag reaches no other arithmetic.
#include "view/quadrature/node_phases.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "util/simd.h"

namespace fvr::detail {

namespace {

constexpr std::size_t kChunk = 256;

// (three loops: one with both the cosine and the sine of a value becomes scalar sincos calls)
FVR_TARGET_CLONES void phases(const double* __restrict k1, const double* __restrict k2, double r1,
                              double r2, long n, double* __restrict c, double* __restrict s) {
  const double a = 2 * std::numbers::pi * r1, b = 2 * std::numbers::pi * r2;
#pragma omp simd
  for (long j = 0; j < n; ++j) c[j] = a * k1[j] + b * k2[j];
#pragma omp simd
  for (long j = 0; j < n; ++j) s[j] = std::sin(c[j]);
#pragma omp simd
  for (long j = 0; j < n; ++j) c[j] = std::cos(c[j]);
}

}  // namespace

void apply_node_phases(const double* k1, const double* k2, double r1, double r2, std::size_t n,
                       std::complex<double>* factor) {
  if (r1 == 0 && r2 == 0) return;
  alignas(64) double c[kChunk], s[kChunk];
  for (std::size_t j0 = 0; j0 < n; j0 += kChunk) {
    const std::size_t m = std::min(kChunk, n - j0);
    phases(k1 + j0, k2 + j0, r1, r2, static_cast<long>(m), c, s);
    for (std::size_t j = 0; j < m; ++j) factor[j0 + j] *= std::complex<double>(c[j], s[j]);
  }
}

}  // namespace fvr::detail
