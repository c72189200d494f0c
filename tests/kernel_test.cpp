// Kernel properties: compact support, the tap polynomials, and the spatial response used for
// premultiplication against an independent quadrature of the kernel's transform.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fvr/error.h"
#include "fvr/kernel.h"

using namespace fvr;

namespace {

std::vector<Kernel> all_kernels() {
  std::vector<Kernel> ks{Kernel(KernelType::nearest, 1, 2.0),
                         Kernel(KernelType::trilinear, 2, 2.0)};
  for (int w = 2; w <= 8; ++w) {
    ks.emplace_back(KernelType::hamming_sinc, w, 2.0);
    ks.emplace_back(KernelType::kaiser_bessel, w, 2.0);
    ks.emplace_back(KernelType::kaiser_bessel, w, 1.5);
  }
  return ks;
}

// Composite Simpson rule of K(u) cos(2 pi nu u) over the support.
double simpson_transform(const Kernel& k, double nu) {
  const int n = 20000;
  const double a = -0.5 * k.width(), h = k.width() / static_cast<double>(n);
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    // Stay a hair inside the ends, where the box and the windows jump to zero.
    const double u = std::clamp(a + i * h, a + 1e-13, -a - 1e-13);
    const double f = k(u) * std::cos(2 * std::numbers::pi * nu * u);
    sum += f * (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2));
  }
  return sum * h / 3;
}

}  // namespace

TEST(Kernel, ZeroOutsideSupport) {
  for (const auto& k : all_kernels()) {
    const double half = 0.5 * k.width();
    for (double u : {half + 1e-9, half + 0.3, half + 1.0, 3 * half + 7.0}) {
      EXPECT_EQ(k(u), 0.0) << k.name() << " u=" << u;
      EXPECT_EQ(k(-u), 0.0) << k.name() << " u=" << -u;
    }
    EXPECT_GT(k(0.0), 0.0) << k.name();
  }
}

TEST(Kernel, IsEven) {
  for (const auto& k : all_kernels())
    for (double u = 0; u < 0.5 * k.width(); u += 0.137) EXPECT_DOUBLE_EQ(k(u), k(-u)) << k.name();
}

TEST(Kernel, SpatialResponseMatchesQuadrature) {
  for (const auto& k : all_kernels()) {
    const double peak = k.spatial(0);
    for (double nu = 0; nu <= 1.5; nu += 0.0625) {
      const double q = simpson_transform(k, nu);
      EXPECT_NEAR(k.spatial(nu), q, 1e-9 * peak) << k.name() << " nu=" << nu;
    }
  }
}

TEST(Kernel, SpatialResponseClosedForms) {
  // Independent checks of the known pairs: box <-> sinc, triangle <-> sinc^2.
  const Kernel box(KernelType::nearest, 1, 2.0), tri(KernelType::trilinear, 2, 2.0);
  EXPECT_NEAR(box.spatial(0.25), std::sin(std::numbers::pi / 4) / (std::numbers::pi / 4), 1e-15);
  EXPECT_NEAR(tri.spatial(0.5), 4 / (std::numbers::pi * std::numbers::pi), 1e-15);
  EXPECT_NEAR(box.spatial(1.0), 0.0, 1e-15);
}

TEST(Kernel, TapPolynomialsMatchKernel) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-40, 40);
  for (const auto& k : all_kernels()) {
    double w[16];
    for (int i = 0; i < 500; ++i) {
      const double x = u(rng);
      const long m0 = k.taps(x, w);
      EXPECT_EQ(m0, static_cast<long>(std::ceil(x - 0.5 * k.width())));
      for (int t = 0; t < k.width(); ++t)
        ASSERT_NEAR(w[t], k(x - static_cast<double>(m0 + t)), 1e-11) << k.name() << " u=" << x;
    }
  }
}

TEST(Kernel, RejectsUnsupportedWidths) {
  EXPECT_THROW(Kernel(KernelType::nearest, 3, 2.0), UsageError);
  EXPECT_THROW(Kernel(KernelType::trilinear, 4, 2.0), UsageError);
  EXPECT_THROW(Kernel(KernelType::kaiser_bessel, 1, 2.0), UsageError);
  EXPECT_THROW(Kernel(KernelType::hamming_sinc, 17, 2.0), UsageError);
  EXPECT_THROW(Kernel(KernelType::kaiser_bessel, 4, 0.5), UsageError);
}

TEST(Kernel, NamesRoundTrip) {
  for (auto t : {KernelType::nearest, KernelType::trilinear, KernelType::hamming_sinc,
                 KernelType::kaiser_bessel})
    EXPECT_EQ(parse_kernel_type(to_string(t)), t);
  EXPECT_THROW(parse_kernel_type("gaussian"), UsageError);
}

TEST(Kernel, KaiserBesselBetaGrowsWithWidth) {
  double last = 0;
  for (int w = 2; w <= 12; ++w) {
    const double b = kaiser_bessel_beta(w, 2.0);
    EXPECT_GT(b, last);
    last = b;
  }
  EXPECT_NEAR(kaiser_bessel_beta(4, 2.0), std::numbers::pi * std::sqrt(9 - 0.8), 1e-12);
}
