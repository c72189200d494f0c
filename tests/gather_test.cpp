// The gathers in passes (src/core/resample/gather.h: prepare_run, then gather_prepared, as the
// Fourier path's row resampler takes its chunks) against the one-sample gather and against the
// scalar double reference (interpolate: the kernel's precise polynomials, taps wrapped by
// division). Property test over random grids (anisotropic, odd and even sizes, paddings 1.5 and 2),
// every width compiled one by one, both precisions, and random runs of 1 to 32 samples of any sign
// of kappa_x, crossing kappa_x = 0 and the wrap of the y and z taps. A wrong first tap, row or flip
// is off by a fraction of the sample itself; the bounds are rounding. Then the tap polynomials'
// evaluation at every degree against a direct sum, and the packed weights against the per-axis
// ones, to the bit. Seeded and repeatable: FVR_GATHER_SEED, FVR_GATHER_CASES.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/resample/gather.h"
#include "core/resample/spectrum_grid.h"
#include "core/resample/width_dispatch.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

namespace fvr {
namespace {

using test_support::env_or;
using test_support::random_noise_volume;
using test_support::Rng;
using test_support::with_random_precision;

constexpr long kChunk = 32;

struct RunResult {
  double worst_one = 0, worst_reference = 0;  // largest |difference| / scale
  long samples = 0, ready = 0, flipped = 0;
};

// The samples base + (k0 + i) step, i < n, in passes and one by one.
template <int W, typename T>
RunResult check_run(const detail::SpectrumGrid<T>& G, const detail::TapTables<T>& taps,
                    const Kernel& kernel, Vec3 base, Vec3 step, long k0, long n, double scale) {
  RunResult out;
  detail::PreparedGather<W, T> prepared[kChunk];
  bool ready[kChunk], flip[kChunk];
  detail::prepare_run<W, T, kChunk>(G, taps, base, step, k0, n, prepared, ready, flip);
  for (long i = 0; i < n; ++i) {
    Vec3 kappa = base + static_cast<double>(k0 + i) * step;
    // (within rounding of kappa_x = 0 either sign is right: the ghost columns hold both)
    if (std::abs(kappa.x) > 1e-12) {
      EXPECT_EQ(flip[i], kappa.x < 0) << "sample " << i;
    }
    if (flip[i]) kappa = -kappa;
    // Ready exactly where the y and z taps do not wrap (away from ties of the first tap)
    bool expect_ready = true, tie = false;
    for (int a = 1; a < 3; ++a) {
      const double v = kappa[a] * G.padded[a] - 0.5 * W;
      tie = tie || std::abs(v - std::round(v)) < 1e-9;
      long m = static_cast<long>(std::ceil(v));
      m = m < 0 ? m + G.padded[a] : m;
      expect_ready = expect_ready && m + W <= G.padded[a];
    }
    if (!tie) {
      EXPECT_EQ(ready[i], expect_ready) << "sample " << i << " kappa " << kappa.y << " " << kappa.z;
    }
    ++out.samples;
    out.flipped += flip[i];
    if (!ready[i]) continue;
    ++out.ready;
    const std::complex<T> v = detail::gather_prepared<W>(G, prepared[i]);
    const std::complex<T> one = detail::interpolate_w<W>(G, taps, kappa);
    const std::complex<T> reference = detail::interpolate(G, kernel, kappa);
    out.worst_one = std::max(out.worst_one, std::abs(std::complex<double>(v - one)) / scale);
    out.worst_reference =
        std::max(out.worst_reference, std::abs(std::complex<double>(v - reference)) / scale);
  }
  return out;
}

template <typename T>
using CheckFn = RunResult (*)(const detail::SpectrumGrid<T>&, const detail::TapTables<T>&,
                              const Kernel&, Vec3, Vec3, long, long, double);

template <typename T>
void check_case(Rng& r, const Volume& v, const SpectrumOptions& o, long c, RunResult& total) {
  SpectrumOptions one = o;
  one.threads = 1;
  const detail::TransformPlan plan(v.geometry(), one);
  const Kernel& kernel = plan.kernel;
  const auto G = detail::build_spectrum_grid<T, float>(plan, v.data.data(), one);
  const detail::TapTables<T> taps(kernel);
  const int w = kernel.width();
  SCOPED_TRACE(::testing::Message()
               << "case " << c << ": " << v.size[0] << "x" << v.size[1] << "x" << v.size[2]
               << ", M " << G->padded[0] << "x" << G->padded[1] << "x" << G->padded[2] << ", width "
               << w << ", " << (std::is_same_v<T, float> ? "float" : "double"));
  const CheckFn<T> check = detail::dispatch_resampler_width(w, [](auto wc) -> CheckFn<T> {
    constexpr int W = decltype(wc)::value;
    if constexpr (W > 0)
      return &check_run<W, T>;
    else
      return nullptr;
  });
  ASSERT_NE(check, nullptr) << "width " << w << " is not compiled one by one";
  // The scale of a sum: the largest stored sample times the kernel's L1 norm per axis, cubed
  double peak = 0;
  for (std::size_t i = 0; i < G->data.size(); ++i)
    peak = std::max(peak, static_cast<double>(std::abs(G->data[i])));
  const double scale = peak * std::pow(detail::kernel_l1(kernel), 3);
  RunResult all;
  for (int k = 0; k < 24; ++k) {
    // A run inside the Nyquist box: any start, a step of a slice period from 1 to 3 times the
    // grid's (so 1/3 to 1 grid cell), sometimes along an axis
    Vec3 step = r.direction();
    if (r.chance(0.2)) step = Vec3{0, 0, 0}, step[static_cast<int>(r.integer(0, 2))] = 1;
    step = step * (1.0 / (r.uniform(1, 3) * *std::max_element(G->padded.begin(), G->padded.end())));
    // As many samples as fit in the box (up to a chunk), starting anywhere they fit
    const double widest = std::max({std::abs(step.x), std::abs(step.y), std::abs(step.z)});
    const long n = r.integer(1, std::min<long>(kChunk, static_cast<long>(0.8 / widest) + 1));
    const long k0 = r.integer(-40, 40);
    Vec3 first;
    for (int a = 0; a < 3; ++a) {
      const double span = (n - 1) * step[a];
      first[a] = r.uniform(-0.5 + std::max(0.0, -span), 0.5 - std::max(0.0, span));
    }
    if (r.chance(0.3)) first.x = -static_cast<double>(n / 2) * step.x;  // the run crosses 0
    const Vec3 base = first - static_cast<double>(k0) * step;
    const RunResult one = check(*G, taps, kernel, base, step, k0, n, scale);
    all.worst_one = std::max(all.worst_one, one.worst_one);
    all.worst_reference = std::max(all.worst_reference, one.worst_reference);
    all.samples += one.samples;
    all.ready += one.ready;
    all.flipped += one.flipped;
  }
  // Rounding: the one-sample gather sums the same rows (only its coordinates are scalars); the
  // reference weighs them in double with the kernel's precise polynomials, the float ones
  // fitted to 3e-8 of its peak
  const bool single = std::is_same_v<T, float>;
  EXPECT_LE(all.worst_one, single ? 1e-6 : 1e-14) << "case " << c;
  EXPECT_LE(all.worst_reference, single ? 2e-6 : 1e-12) << "case " << c;
  EXPECT_GT(all.ready, 0) << "case " << c;
  total.samples += all.samples;
  total.ready += all.ready;
  total.flipped += all.flipped;
}

TEST(GatherPasses, MatchTheOneSampleGatherAndTheScalarReference) {
  const long seed = env_or("FVR_GATHER_SEED", 1), cases = env_or("FVR_GATHER_CASES", 24);
  constexpr int widths[] = {2, 3, 4, 5, 6, 7, 8, 10};
  RunResult total;
  for (long c = 0; c < cases; ++c) {
    Rng r(static_cast<unsigned long>(seed * 7919 + c));
    const Volume v = random_noise_volume(r, {r.integer(3, 24), r.integer(3, 24), r.integer(3, 24)});
    SpectrumOptions o;
    o.threads = 1;
    o.kernel_width = widths[r.integer(0, 7)];
    o.oversampling = r.chance(0.5) ? 1.5 : 2.0;
    with_random_precision(r, o, [&](auto t) { check_case<decltype(t)>(r, v, o, c, total); });
  }
  // The runs crossed kappa_x = 0 and the wrap of the y and z taps (the other branches)
  EXPECT_GT(total.flipped, 0);
  EXPECT_LT(total.flipped, total.samples);
  EXPECT_LT(total.ready, total.samples);
}

// The polynomial evaluation (Estrin's scheme at degrees 8 and 12, Horner's at the others) against a
// direct sum of c_p s^p in long double, every degree to 24, random coefficients and s in [-1, 1];
// each lane its own polynomial.
TEST(GatherPasses, PolynomialsOfEveryDegree) {
  const long seed = env_or("FVR_GATHER_SEED", 1);
  Rng r(static_cast<unsigned long>(seed * 7907));
  using V = detail::simd<double, 4>;
  for (int degree = 0; degree <= 24; ++degree)
    for (int k = 0; k < 20; ++k) {
      std::vector<double> coef(static_cast<std::size_t>(degree + 1) * 4);
      for (double& x : coef) x = r.uniform(-1, 1);
      V s;
      for (int l = 0; l < 4; ++l) s[l] = r.uniform(-1, 1);
      const V got = detail::polynomial(coef.data(), 4, degree, s);
      for (int l = 0; l < 4; ++l) {
        long double want = 0, size = 0, power = 1;
        for (int p = 0; p <= degree; ++p, power *= s[l]) {
          want += coef[p * 4 + l] * power;
          size += std::abs(coef[p * 4 + l] * power);
        }
        // Each term takes at most 2 degree roundings by either scheme
        EXPECT_LE(std::abs(static_cast<long double>(got[l]) - want),
                  2.0L * (degree + 1) * 1.2e-16L * size)
            << "degree " << degree << ", lane " << l;
      }
    }
}

// The packed weights of the passes (one polynomial for the three axes) equal the per-axis
// weights of the other paths (the spread, the runtime widths, the Hartley gathers) to the bit.
template <int W, typename T>
void check_packed_weights(Rng& r) {
  const Kernel kernel(KernelType::kaiser_bessel, W, r.chance(0.5) ? 1.5 : 2.0);
  const detail::TapTables<T> taps(kernel);
  for (int k = 0; k < 50; ++k) {
    double u[3];
    long m[3];
    for (double& x : u) x = r.uniform(-100, 100);
    const auto packed = detail::packed_tap_weights<W>(taps, u, m);
    for (int a = 0; a < 3; ++a) {
      long ma;
      const auto axis =
          detail::tap_weights<detail::padded_width(W)>(taps.yz.data(), taps.degree, u[a], W, ma);
      EXPECT_EQ(ma, m[a]);
      for (int t = 0; t < W; ++t)
        EXPECT_EQ(packed[a * W + t], axis[t]) << "width " << W << ", axis " << a << ", tap " << t;
    }
  }
}

TEST(GatherPasses, PackedWeightsEqualThePerAxisWeights) {
  const long seed = env_or("FVR_GATHER_SEED", 1);
  Rng r(static_cast<unsigned long>(seed * 7901));
  [&]<int... W>(std::integer_sequence<int, W...>) {
    ((check_packed_weights<W + 2, float>(r), check_packed_weights<W + 2, double>(r)), ...);
  }
  (std::make_integer_sequence<int, 7>{});  // widths 2 to 8
  check_packed_weights<10, float>(r);
  check_packed_weights<10, double>(r);
}

}  // namespace
}  // namespace fvr
