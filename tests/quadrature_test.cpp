// The view as a quadrature (src/core/quadrature): the Gauss-Legendre rules against Boost's
// Legendre roots, the node counts against the exponentials they promise to integrate, a view's
// rule against the closed-form transform of its region, the image transform against direct
// sums (and its adjoint), and whole views of random noise volumes against the exact
// band-limited projection (truth/exact_projection.h) at every tolerance.
#include <gtest/gtest.h>

#include <boost/math/special_functions/legendre.hpp>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <vector>

#include "fvr/backprojection.h"
#include "fvr/projector.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"
#include "truth/exact_projection.h"
#include "view/quadrature/gauss_legendre.h"
#include "view/quadrature/image_transform.h"
#include "view/quadrature/slice_region.h"
#include "view/quadrature/slice_rule.h"

namespace fvr {
namespace {

using detail::gauss_count;
using detail::gauss_legendre;
using test_support::env_or;
using test_support::Rng;

TEST(GaussLegendre, NodesAndWeightsAreBoostsLegendreRoots) {
  for (int n : {1, 2, 3, 4, 5, 8, 17, 64, 255, 1000}) {
    const auto& g = gauss_legendre(n);
    const std::vector<double> roots = boost::math::legendre_p_zeros<double>(n);  // >= 0
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += g.weights[i];
    EXPECT_NEAR(sum, 2, 1e-13) << n;
    for (std::size_t r = 0; r < roots.size(); ++r) {
      // Ascending nodes: the non-negative roots from the middle on
      const int idx = n / 2 + static_cast<int>(r);
      const double x = roots[r];
      EXPECT_NEAR(g.nodes[idx], x, 1e-14 * std::max(1.0, double(n) / 100)) << n << " " << r;
      const double d = boost::math::legendre_p_prime(n, x);
      EXPECT_NEAR(g.weights[idx], 2 / ((1 - x * x) * d * d), 1e-13) << n << " " << r;
    }
  }
}

// The promise of gauss_count: every exp(i w x), |w| <= omega, integrated over [-1, 1] within eps
// of the length 2 (its integral 2 sin(w) / w).
TEST(GaussLegendre, CountsIntegrateEveryExponentialUpToTheirFrequency) {
  for (double eps : {1e-2, 1e-3, 1e-5, 1e-7, 1e-10, 1e-14})
    for (double omega : {0.0, 0.5, 3.0, 10.0, 40.0, 150.0, 600.0, 2500.0}) {
      const int n = gauss_count(omega, eps);
      const auto& g = gauss_legendre(n);
      double worst = 0;
      for (int s = 0; s <= 400; ++s) {
        const double w = omega * s / 400;
        double q = 0;
        for (int i = 0; i < n; ++i) q += g.weights[i] * std::cos(w * g.nodes[i]);
        const double exact = w == 0 ? 2 : 2 * std::sin(w) / w;
        worst = std::max(worst, std::abs(q - exact) / 2);
      }
      EXPECT_LE(worst, eps) << "omega " << omega << " eps " << eps << " n " << n;
      // and not wastefully: a third fewer nodes than asked for the top frequency would fail
      if (omega >= 40) {
        EXPECT_LT(n, omega / 2 * 1.5 + 40) << omega;
      }
    }
}

// A random volume geometry and view, as the property tests draw them.
struct Case {
  Volume volume;
  View view;
};
Case random_case(Rng& r, long max_side, int max_pixels) {
  const std::array<std::int64_t, 3> n{r.integer(3, max_side), r.integer(3, max_side),
                                      r.integer(3, max_side)};
  Volume v = test_support::random_noise_volume(r, n);
  View view = test_support::random_view(r, v.geometry(), max_pixels);
  return {std::move(v), view};
}

// The rule integrates each exponential the image needs, exp(2 pi i k . y) for |y . e_i| up to
// the region's bandwidths, within its eps times the region's area: against the closed form.
TEST(SliceRule, IntegratesTheRegionsExponentialsToItsTolerance) {
  const long cases = env_or("FVR_QUADRATURE_CASES", 24);
  Rng r(env_or("FVR_QUADRATURE_SEED", 20261223));
  for (long c = 0; c < cases; ++c) {
    const Case k = random_case(r, 40, 64);
    const double eps = std::pow(10.0, -r.uniform(2, 12));
    const detail::SliceRegion region = detail::slice_region(k.volume.geometry(), k.view);
    if (region.vertices.empty()) continue;
    const detail::SliceRule rule = detail::slice_rule(region, eps);
    ASSERT_EQ(rule.size(), detail::slice_rule_size(region, eps));
    std::vector<truth::P2> poly;
    for (const auto& p : region.vertices) poly.push_back({p.k1, p.k2});
    const double radius = truth::polygon_radius(poly), area = region.area();
    EXPECT_NEAR(truth::polygon_transform(poly, 0, 0, radius).real(), area, 1e-12 * area);
    double worst = 0;
    for (int i = 0; i <= 16; ++i)
      for (int j = 0; j <= 16; ++j) {
        const double y1 = region.band1 * (i / 8.0 - 1), y2 = region.band2 * (j / 8.0 - 1);
        std::complex<double> q = 0;
        for (std::size_t n = 0; n < rule.size(); ++n)
          q += rule.weight[n] *
               std::polar(1.0, 2 * std::numbers::pi * (rule.k1[n] * y1 + rule.k2[n] * y2));
        worst = std::max(worst, std::abs(q - truth::polygon_transform(poly, y1, y2, radius)));
      }
    EXPECT_LE(worst, std::max(2 * eps, 1e-13) * area) << "case " << c << " eps " << eps;
  }
}

// The image transform against the direct sum 2 Re sum_j c_j exp(2 pi i t_j . (m - centre)),
// and its adjoint against it: <A c, y> = Re <c, A^T y>.
template <typename T>
void check_image_transform(Rng& r, double eps, double bound) {
  const int W = static_cast<int>(r.integer(1, 40)), H = static_cast<int>(r.integer(1, 40));
  const std::size_t n = static_cast<std::size_t>(r.integer(1, 300));
  std::vector<double> t1(n), t2(n);
  std::vector<std::complex<T>> c(n);
  for (std::size_t j = 0; j < n; ++j) {
    t1[j] = r.uniform(0, 0.5);
    t2[j] = r.uniform(-0.5, 0.5);
    const double re = r.uniform(-1, 1), im = r.uniform(-1, 1);
    c[j] = {T(re), T(im)};
  }
  const detail::ImageTransform<T> plan(W, H, eps);
  std::vector<T> img(static_cast<std::size_t>(W) * H);
  plan.forward(t1.data(), t2.data(), c.data(), n, img.data(), 2);
  double l1 = 0, worst = 0;
  for (auto z : c) l1 += 2 * std::abs(std::complex<double>(z));
  for (int b = 0; b < H; ++b)
    for (int a = 0; a < W; ++a) {
      double s = 0;
      for (std::size_t j = 0; j < n; ++j)
        s += 2 *
             (std::complex<double>(c[j]) *
              std::polar(1.0, 2 * std::numbers::pi * (t1[j] * (a - W / 2) + t2[j] * (b - H / 2))))
                 .real();
      worst = std::max(worst, std::abs(img[b * W + a] - s));
    }
  EXPECT_LE(worst / l1, bound) << W << "x" << H << " nodes " << n << " eps " << eps;
  // The adjoint
  std::vector<T> y(img.size());
  for (T& v : y) v = static_cast<T>(r.uniform(-1, 1));
  std::vector<std::complex<T>> d(n);
  plan.adjoint(y.data(), t1.data(), t2.data(), n, d.data(), 2);
  double lhs = 0, rhs = 0, scale = 0;
  for (std::size_t i = 0; i < y.size(); ++i) lhs += double(img[i]) * y[i];
  for (std::size_t j = 0; j < n; ++j) {
    rhs += (std::conj(std::complex<double>(c[j])) * std::complex<double>(d[j])).real();
    scale += std::abs(std::complex<double>(c[j])) * std::abs(std::complex<double>(d[j]));
  }
  EXPECT_LE(std::abs(lhs - rhs) / scale, sizeof(T) == 4 ? 1e-6 : 1e-13) << lhs << " " << rhs;
}

TEST(ImageTransform, EqualsTheDirectSumAndItsAdjointIsItsTranspose) {
  const long cases = env_or("FVR_QUADRATURE_CASES", 24);
  Rng r(env_or("FVR_QUADRATURE_SEED", 20261223) + 1);
  for (long c = 0; c < cases; ++c) {
    const double eps = std::pow(10.0, -r.uniform(2, 6));
    // The width's rule gives about 10^(1 - w) <= eps of the strengths' l1 norm (FINUFFT's)
    check_image_transform<float>(r, eps, std::max(2 * eps, 2e-7));
    const double eps2 = std::pow(10.0, -r.uniform(2, 14));
    check_image_transform<double>(r, eps2, std::max(2 * eps2, 1e-14));
  }
}

// Whole views of random noise volumes (energy up to the Nyquist faces and cut borders: the
// lattice's hardest case) against the exact band-limited projection, relative to its peak.
double view_error(const Case& k, double tolerance, Precision precision) {
  SpectrumOptions o;
  o.quadrature = Quadrature::gauss;
  o.tolerance = tolerance;
  o.precision = precision;
  o.threads = 2;
  const Spectrum spectrum(k.volume, o);
  ProjectStats st;
  const Image img = spectrum.project(k.view, {}, &st);
  EXPECT_GT(st.nodes, 0u);
  const std::vector<double> truth = truth::exact_projection(k.volume, k.view);
  double peak = 0, worst = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    peak = std::max(peak, std::abs(truth[i]));
    worst = std::max(worst, std::abs(img.pixels[i] - truth[i]));
  }
  return worst / peak;
}

TEST(QuadratureView, RandomViewsOfNoiseMeetEveryToleranceAgainstTheExactProjection) {
  const long cases = env_or("FVR_QUADRATURE_CASES", 24);
  Rng r(env_or("FVR_QUADRATURE_SEED", 20261223) + 2);
  const auto& levels = truth::kToleranceLevels;
  double worst[4] = {};
  for (long c = 0; c < cases; ++c) {
    const Case k = random_case(r, 14, 28);
    const truth::ToleranceLevel& l = levels[c % 4];
    const double e = view_error(k, l.tolerance, l.precision);
    worst[c % 4] = std::max(worst[c % 4], e);
    EXPECT_LE(e, l.bound) << "case " << c << " tolerance " << l.tolerance << " volume "
                          << k.volume.size[0] << "x" << k.volume.size[1] << "x" << k.volume.size[2]
                          << " view " << k.view.width << "x" << k.view.height;
  }
  for (int i = 0; i < 4; ++i)
    std::printf("tolerance %g: worst %.2e of %ld cases\n", levels[i].tolerance, worst[i],
                (cases + 3 - i) / 4);
}

// An axis view with pixels on the voxel centres is the exact voxel sums times the spacing.
TEST(QuadratureView, AxisViewsAreTheVoxelSums) {
  Rng r(7);
  Volume v({13, 10, 9}, {1.5, 0.8, 1.5});
  for (float& x : v.data) x = static_cast<float>(r.uniform(-1, 1));
  ViewRequest q;  // along +y, up +z: columns x, rows -z
  q.width = 13;
  q.height = 9;
  q.pixel_spacing = 1.5;
  const View view = resolve_view(q, v.geometry());
  for (double tol : {1e-3, 1e-5}) {
    SpectrumOptions o;
    o.quadrature = Quadrature::gauss;
    o.tolerance = tol;
    const Image img = Spectrum(v, o).project(view);
    double peak = 0, worst = 0;
    for (int b = 0; b < 9; ++b)
      for (int a = 0; a < 13; ++a) {
        double s = 0;
        for (int j = 0; j < 10; ++j) s += v.data[((8 - b) * 10 + j) * 13 + a];
        s *= 0.8;
        peak = std::max(peak, std::abs(s));
        worst = std::max(worst, std::abs(img.at(a, b) - s));
      }
    EXPECT_LE(worst / peak, tol) << tol;
  }
}

// The projection on the Gauss nodes is one linear map and Projector's adjoint (the back-
// projection on the same nodes) its transpose: <A x, y> = <x, A^T y> for random noise x, y over
// random grids (anisotropic, rotated, reflected), views, sizes and tolerances.
TEST(QuadratureView, DotProductTestOverRandomGeometry) {
  const long cases = env_or("FVR_QUADRATURE_CASES", 24);
  Rng r(env_or("FVR_QUADRATURE_SEED", 20261223) + 3);
  for (long c = 0; c < cases; ++c) {
    const std::array<std::int64_t, 3> n{r.integer(2, 14), r.integer(2, 14), r.integer(2, 14)};
    const Volume v = test_support::random_noise_volume(r, n);
    std::vector<View> views;
    const long count = r.integer(1, 3);
    for (long i = 0; i < count; ++i) views.push_back(test_support::random_view(r, v, 20));
    SpectrumOptions o;
    o.quadrature = Quadrature::gauss;
    o.tolerance = std::pow(10.0, -r.uniform(2, 5));
    const bool single = r.chance(0.5);
    o.precision = single ? Precision::single : Precision::double_;
    const Projector A(v.geometry(), views, o);
    std::vector<double> x(A.volume_size()), y(A.stack_size());
    for (double& e : x) e = r.uniform(-1, 1);
    for (double& e : y) e = r.uniform(-1, 1);
    std::vector<double> Ax(y.size()), Aty(x.size());
    A.forward(x, Ax);
    A.adjoint(y, Aty);
    double lhs = 0, rhs = 0, nAx = 0, ny = 0, nx = 0, nAty = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      lhs += Ax[i] * y[i];
      nAx += Ax[i] * Ax[i];
      ny += y[i] * y[i];
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      rhs += x[i] * Aty[i];
      nx += x[i] * x[i];
      nAty += Aty[i] * Aty[i];
    }
    // The transforms' rounding is bounded by norms: the larger Cauchy-Schwarz bound
    const double scale = std::max(std::sqrt(nAx * ny), std::sqrt(nx * nAty));
    EXPECT_LE(std::abs(lhs - rhs) / scale, single ? 1e-6 : 1e-12)
        << "case " << c << (single ? " float" : " double") << " grid " << n[0] << "x" << n[1] << "x"
        << n[2] << " tolerance " << o.tolerance << " width " << A.settings().width << " pad "
        << A.settings().oversampling << " view " << views[0].width << "x" << views[0].height
        << " views " << views.size();
    EXPECT_GT(nAx, 0);
  }
}

// Projector's forward on the Gauss nodes is Spectrum::project's image.
TEST(QuadratureView, ProjectorForwardIsTheRenderedImage) {
  Rng r(11);
  const Volume v = test_support::random_noise_volume(r, {9, 12, 7});
  const View view = test_support::random_view(r, v, 24);
  SpectrumOptions o;
  o.quadrature = Quadrature::gauss;
  const Image img = Spectrum(v, o).project(view);
  const Projector A(v.geometry(), {view}, o);
  std::vector<float> stack(A.stack_size());
  A.forward(v.data, stack);
  for (std::size_t i = 0; i < stack.size(); ++i) ASSERT_EQ(stack[i], img.pixels[i]) << i;
}

}  // namespace
}  // namespace fvr
