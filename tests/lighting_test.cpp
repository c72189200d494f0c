// Depth cueing and shading against closed-form truth: the lit line integrals of band-limited
// Gaussian blobs (oblique views, anisotropic blobs and voxels, rotated frames, cropped and
// off-centre fields of view), exact weighted voxel sums for axis views, and the checks of bad
// requests. Property test knobs: FVR_LIGHT_SEED, FVR_LIGHT_CASES.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/lighting.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;
using test_support::Rng;

namespace {

// Worst error of lit renders over every blob case and view.
double worst_lit_error(const SpectrumOptions& opt, const Lighting& light) {
  double worst = 0;
  for (const auto& c : cases::blob_cases()) {
    const Spectrum sp(sample_blobs(c.blobs, c.grid), opt);
    ProjectOptions po;
    po.lighting = light;
    for (const auto& req : c.views) {
      const View view = resolve_view(req, c.grid);
      const double e = cases::relative_error(sp.project(view, po),
                                             blob_lit_projection(c.blobs, view, light, c.grid));
      worst = std::max(worst, e);
    }
  }
  return worst;
}

Lighting cue(double k) {
  Lighting l;
  l.depth_cue = k;
  return l;
}

Lighting shade(Vec3 light, double ambient, double k = 0) {
  Lighting l;
  l.light = light;
  l.ambient = ambient;
  l.depth_cue = k;
  return l;
}

}  // namespace

TEST(Lighting, ClosedFormIsThePlainProjectionWithoutLighting) {
  // The truth itself: no lighting gives blob_projection; a depth cue of 1 halves nothing at the
  // image plane but weighs a blob behind it less than one in front.
  const auto c = cases::blob_cases()[0];
  const View view = resolve_view(c.views[0], c.grid);
  EXPECT_LE(cases::relative_error(blob_lit_projection(c.blobs, view, {}, c.grid),
                                  blob_projection(c.blobs, view)),
            1e-6);
  GaussianBlob near, far;
  near.mean = view.center - 10.0 * view.direction;
  far.mean = view.center + 10.0 * view.direction;
  for (int i = 0; i < 3; ++i) near.covariance.m[i][i] = 9;
  far.covariance = near.covariance;
  View one = view;
  one.width = one.height = 1;
  one.center = view.center;
  const double a = blob_lit_projection({near}, one, cue(1), c.grid).at(0, 0);
  const double b = blob_lit_projection({far}, one, cue(1), c.grid).at(0, 0);
  const double plain = blob_projection({near}, one).at(0, 0);
  const double D = 0.5 * std::sqrt(36.0 * 36 + 63.0 * 63 + 44.0 * 44);
  EXPECT_NEAR(a, plain * (1 + 10 / D), 1e-4 * plain);
  EXPECT_NEAR(b, plain * (1 - 10 / D), 1e-4 * plain);
}

TEST(Lighting, DepthCueMatchesClosedForm) {
  for (double k : {0.5, 1.0}) {
    const double e = worst_lit_error({}, cue(k));
    EXPECT_LE(e, 1e-3) << "K = " << k;
    RecordProperty("error_K" + std::to_string(k), std::to_string(e));
  }
}

TEST(Lighting, DepthCueMatchesClosedFormAtTolerance1e4) {
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.tolerance = 1e-4;
  const double e = worst_lit_error(opt, cue(1));
  EXPECT_LE(e, 1e-4);
  RecordProperty("error", std::to_string(e));
}

TEST(Lighting, DepthCueAtARunTimeWidth) {
  // Width 12: the derivative's gathers of the resampler that reads the width at run time
  // (width_dispatch.h), in both precisions
  for (Precision p : {Precision::single, Precision::double_}) {
    SpectrumOptions opt = fvr::test_support::test_spectrum_options();
    opt.kernel_width = 12;
    opt.precision = p;
    const double e = worst_lit_error(opt, cue(1));
    EXPECT_LE(e, 1e-4) << (p == Precision::single ? "float" : "double");
    RecordProperty(p == Precision::single ? "error_float" : "error_double", std::to_string(e));
  }
}

TEST(Lighting, ShadingMatchesClosedForm) {
  EXPECT_LE(worst_lit_error({}, shade({1, -2, 0.5}, 0.3)), 1e-3);
  EXPECT_LE(worst_lit_error({}, shade({-0.2, 0.4, 1}, 0, 0.8)), 1e-3);
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.tolerance = 1e-4;
  const double e = worst_lit_error(opt, shade({0.3, 1, -1}, 0.25, 1));
  EXPECT_LE(e, 1e-4);
  RecordProperty("error_1e-4", std::to_string(e));
}

TEST(Lighting, DoublePrecision) {
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.precision = Precision::double_;
  opt.tolerance = 1e-5;
  EXPECT_LE(worst_lit_error(opt, shade({1, 1, 1}, 0.5, 0.7)), 2e-5);
}

TEST(Lighting, AxisViewsAreExactWeightedVoxelSums) {
  // Any volume, pixels on voxel centres: the depth-cued image is sum_i (1 - K t_i / D) v_i dz.
  Volume v({21, 16, 18}, {1, 1, 1.5}, {2, -3, 1});
  Rng r(5);
  for (float& x : v.data) x = static_cast<float>(r.uniform(0, 1));
  // White noise has energy up to the Nyquist faces, where the kernel's derivative aliases
  // most: measured 1.2e-4 at tolerance 1e-4 (the plain image is exact there), 1.5e-4 at 1e-3.
  ProjectOptions po;
  po.lighting = cue(1);
  const double D = 0.5 * std::sqrt(20.0 * 20 + 15.0 * 15 + 25.5 * 25.5);
  for (auto [tolerance, bound] : {std::pair{1e-3, 1e-3}, std::pair{1e-4, 3e-4}})
    for (int sign : {1, -1}) {
      SpectrumOptions opt = fvr::test_support::test_spectrum_options();
      opt.tolerance = tolerance;
      const Spectrum sp(v, opt);
      const View view = cases::axis_view(v, 2, sign);
      Image truth(view.width, view.height, view.pixel_spacing);
      for (int b = 0; b < view.height; ++b)
        for (int a = 0; a < view.width; ++a) {
          const Vec3 idx = v.index(view.pixel_center(a, b));
          double sum = 0;
          for (std::int64_t k = 0; k < v.size[2]; ++k) {
            const Vec3 x = v.world({std::round(idx.x), std::round(idx.y), static_cast<double>(k)});
            const double t = dot(x - view.center, view.direction);
            sum += (1 - t / D) * v.at(std::lround(idx.x), std::lround(idx.y), k);
          }
          truth.at(a, b) = static_cast<float>(sum * v.spacing.z);
        }
      const double e = cases::relative_error(sp.project(view, po), truth);
      EXPECT_LE(e, bound) << "sign " << sign << ", tolerance " << tolerance;
      RecordProperty("error_sign" + std::to_string(sign) + "_tol" + std::to_string(tolerance),
                     std::to_string(e));
    }
}

TEST(Lighting, ShadedAxisViewsAreTheDerivativeOfTheVoxelSums) {
  // Shading at every frequency up to the image's Nyquist lines: an axis view of white noise
  // with pixels on voxel centres is the voxel-sum image P, exactly, at whole-pixel periods, so
  // the shaded view is A P - (1 - A) h d_l P with d_l the band-limited derivative of P over the
  // period L (a direct DFT of P zero-extended to L; on the Nyquist lines the two sides' factors
  // average, so their derivative terms cancel). The light lies in the image plane.
  Volume v({12, 12, 12}, {1, 1, 1}, {1, -2, 3});
  Rng r(9);
  for (float& x : v.data) x = static_cast<float>(r.uniform(0, 1));
  SpectrumOptions opt;  // the lattice: the truth is the voxel sums' DFT over its period
  opt.quadrature =
      Quadrature::lattice;  // a wide kernel (noise's aliasing) at a fixed period: the exactness
  opt.kernel_width = 8;     // holds at any whole-pixel period (and the DFT stays small)
  opt.period = 2;
  const Spectrum sp(v, opt);
  const View view = cases::axis_view(v, 2, 1);
  const Lighting light = shade(0.6 * view.right + 0.8 * view.up, 0.3);
  ProjectOptions po;
  po.lighting = light;
  ProjectStats stats;
  const Image img = sp.project(view, po, &stats);
  const Image p = cases::voxel_sums(v, view, 2);
  const long L = std::lround(stats.period / view.pixel_spacing);
  ASSERT_NEAR(stats.period / view.pixel_spacing, L, 1e-9);
  const long W = view.width, H = view.height;
  ASSERT_GE(L, W);
  // sigma = A + 2 pi i B eta . l, B = -(1 - A) h, eta = (k1 e1 + k2 e2) / (L ps), e2 = -up
  const double B = -(1 - light.ambient) * 1.0, l1 = dot(view.right, light.light),
               l2 = dot(-1.0 * view.up, light.light);
  const auto freq = [&](long k) { return k == L / 2 && L % 2 == 0 ? 0 : (k > L / 2 ? k - L : k); };
  std::vector<std::complex<double>> spec(L * L);
  for (long k2 = 0; k2 < L; ++k2)
    for (long k1 = 0; k1 < L; ++k1) {
      std::complex<double> sum = 0;
      for (long b = 0; b < H; ++b)
        for (long a = 0; a < W; ++a)
          sum += static_cast<double>(p.at(a, b)) *
                 std::polar(1.0, -2 * std::numbers::pi * (k1 * a + k2 * b) / double(L));
      const double eta_l = (freq(k1) * l1 + freq(k2) * l2) / (L * view.pixel_spacing);
      spec[k2 * L + k1] =
          sum * std::complex<double>(light.ambient, 2 * std::numbers::pi * B * eta_l);
    }
  Image truth(view.width, view.height, view.pixel_spacing);
  for (long b = 0; b < H; ++b)
    for (long a = 0; a < W; ++a) {
      std::complex<double> sum = 0;
      for (long k2 = 0; k2 < L; ++k2)
        for (long k1 = 0; k1 < L; ++k1)
          sum += spec[k2 * L + k1] *
                 std::polar(1.0, 2 * std::numbers::pi * (k1 * a + k2 * b) / double(L));
      truth.at(a, b) = static_cast<float>(sum.real() / double(L * L));
    }
  const double e = cases::relative_error(img, truth);
  EXPECT_LE(e, 1e-5) << "period " << L;  // measured 1e-6
  RecordProperty("error", std::to_string(e));
  RecordProperty("period", std::to_string(L));
}

TEST(Lighting, RandomGeometryMatchesClosedForm) {
  // Random anisotropic grids in rotated or reflected frames, random blobs, views, fields of
  // view, depth cues, lights, ambients, tolerances and precisions.
  const long seed = test_support::env_or("FVR_LIGHT_SEED", 20261216);
  const long count = test_support::env_or("FVR_LIGHT_CASES", 20);
  Rng r(static_cast<unsigned long>(seed));
  double worst = 0;
  for (long i = 0; i < count; ++i) {
    VolumeGeometry g;
    for (int a = 0; a < 3; ++a) g.spacing[a] = r.uniform(0.6, 1.6);
    const double smax = std::max({g.spacing.x, g.spacing.y, g.spacing.z});
    for (int a = 0; a < 3; ++a)  // room for blobs of 2.2 spacings, 6 of them from every face
      g.size[a] = static_cast<long>(std::ceil(13 * 2.2 * smax / g.spacing[a])) + r.integer(1, 12);
    g.origin = {r.uniform(-20, 20), r.uniform(-20, 20), r.uniform(-20, 20)};
    g.direction = test_support::random_frame(r);
    // Drawn in statements of their own, last argument first (as GCC evaluated them when they
    // were the call's arguments, whose order is unspecified: the cases stay)
    const bool anisotropic = r.chance(0.7);
    const auto seed = static_cast<unsigned>(r.integer(1, 1 << 30));
    const auto count = static_cast<int>(r.integer(1, 5));
    const auto blobs = random_blobs(g, count, seed, anisotropic);
    SpectrumOptions opt = fvr::test_support::test_spectrum_options();
    opt.tolerance = r.chance(0.5) ? 1e-3 : 1e-4;
    const bool dbl = r.chance(0.3);
    if (dbl) opt.precision = Precision::double_;
    Lighting light;
    if (r.chance(0.8)) light.depth_cue = r.uniform(0, 1);
    if (r.chance(0.6) || !light.active()) {
      light.light = r.direction();
      light.ambient = r.chance(0.2) ? 0 : r.uniform(0, 1);
    }
    ViewRequest req;
    req.direction = r.direction();
    req.up = r.direction();
    if (std::abs(dot(req.direction, req.up)) > 0.95)
      req.up = {-req.direction.y, req.direction.x, 0.3};
    req.pixel_spacing = g.min_spacing() * r.uniform(0.7, 1.5);
    if (r.chance(0.4)) {
      req.width = static_cast<int>(r.integer(9, 40));
      req.height = static_cast<int>(r.integer(9, 40));
      req.center = g.center() + Vec3{r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5)};
    }
    const View view = resolve_view(req, g);
    const Spectrum sp(sample_blobs(blobs, g), opt);
    ProjectOptions po;
    po.lighting = light;
    const double e =
        cases::relative_error(sp.project(view, po), blob_lit_projection(blobs, view, light, g));
    const double allowed = opt.tolerance;
    EXPECT_LE(e, allowed) << "case " << i << " seed " << seed << ": " << light.describe()
                          << (dbl ? ", double" : ", float") << ", tolerance " << opt.tolerance;
    worst = std::max(worst, e / allowed);
  }
  RecordProperty("worst_of_allowed", std::to_string(worst));
}

TEST(Lighting, BadRequestsAreUsageErrors) {
  const auto c = cases::blob_cases()[0];
  const Spectrum sp(sample_blobs(c.blobs, c.grid), fvr::test_support::test_spectrum_options());
  const View view = resolve_view(c.views[0], c.grid);
  ProjectOptions po;
  po.lighting.depth_cue = 1.5;
  EXPECT_THROW(sp.project(view, po), UsageError);
  po.lighting.depth_cue = NAN;
  EXPECT_THROW(sp.project(view, po), UsageError);
  po.lighting = shade({1, 0, 0}, 2);
  EXPECT_THROW(sp.project(view, po), UsageError);
  po.lighting = cue(0.5);
  po.energy_threshold = 0.01;
  EXPECT_THROW(sp.project(view, po), UsageError);
  SpectrumOptions hartley;  // the lattice's (the quadrature has no Hartley path)
  hartley.transform = Transform::hartley;
  const Spectrum hs(sample_blobs(c.blobs, c.grid), hartley);
  ProjectOptions lit;
  lit.lighting = cue(0.5);
  EXPECT_THROW(hs.project(view, lit), UsageError);
  po.lighting = shade({1e-200, 0, 0}, 0.5);  // a length that squares to zero
  po.energy_threshold = 0;
  EXPECT_THROW(sp.project(view, po), UsageError);
  SpectrumOptions nearest = fvr::test_support::test_spectrum_options();
  nearest.kernel = KernelType::nearest;
  const Spectrum ns(sample_blobs(c.blobs, c.grid), nearest);
  EXPECT_THROW(ns.project(view, lit), UsageError);  // no derivative to gather
  EXPECT_NO_THROW(ns.project(view, ProjectOptions{}));
  EXPECT_THROW(Lighting::parse_shade("1e-200,0,0"), UsageError);
  EXPECT_EQ(Lighting::parse_shade(" 1 , 2,3 ").light.y, 2);
  EXPECT_THROW(Lighting::parse_shade("1,2"), UsageError);
  EXPECT_THROW(Lighting::parse_shade("0,0,0"), UsageError);
  EXPECT_THROW(Lighting::parse_shade("1,x,0"), UsageError);
  EXPECT_THROW(Lighting::parse_shade("1,0,0,1.5"), UsageError);
  const Lighting l = Lighting::parse_shade("1,2,3");
  EXPECT_EQ(l.ambient, 0.1);
  EXPECT_EQ(l.light.z, 3);
}
