// The Hartley path (real 3-D and 2-D Hartley transforms) renders the same images as the Fourier
// path, and its spectrum is the same continuous transform.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;

TEST(Hartley, ImagesEqualTheFourierPath) {
  double worst = 0;
  for (const auto& c : cases::blob_cases()) {
    const Volume vol = sample_blobs(c.blobs, c.grid);
    SpectrumOptions opt = fvr::test_support::test_spectrum_options();
    const Spectrum fourier(vol, opt);
    opt.transform = Transform::hartley;
    const Spectrum hartley(vol, opt);
    EXPECT_EQ(hartley.settings().transform, Transform::hartley);
    for (const auto& req : c.views) {
      const View view = resolve_view(req, c.grid);
      const double e = cases::relative_error(hartley.project(view), fourier.project(view));
      EXPECT_LE(e, 1e-5) << c.name;
      worst = std::max(worst, e);
    }
  }
  RecordProperty("worst", std::to_string(worst));
}

// Width by width (1 to 16, both precisions): the Hartley gathers (one function per compiled
// width, one for the widths read at run time) against the Fourier path's, which width_test
// checks against a direct computation. The two differ only by rounding, so the bound is a few
// hundred ulps of the precision relative to the image's peak. The views are random: a sample
// whose taps tie (u - W/2 an integer, as in the axis-aligned and rational views of
// oblique_views) may take either window (width_test); the Hartley path's gathers at kappa and
// -kappa take the window of the one with kappa_x >= 0 and its reflection, as the Fourier path
// does. The even widths use the Hamming-weighted sinc, whose edge weight K(W/2) is 0: the
// origin's window is a tie at every even width, its taps -W/2 .. W/2 - 1 are not symmetric, and
// with a nonzero edge weight (Kaiser-Bessel) the odd part of those taps enters the Fourier
// path's imaginary part but the Hartley path's real part (measured 1e-5 of the peak at width 4
// in double on axis-aligned views, 5e-7 at 6, 5e-8 at 8: within the kernel's error, not
// rounding; 1e-4, 9e-6 and 2e-7 when the Hartley path took the window of each of kappa and
// -kappa).
TEST(Hartley, EveryWidthEqualsTheFourierPath) {
  VolumeGeometry grid;
  grid.size = {33, 30, 35};
  grid.spacing = {0.9, 1.0, 0.8};
  const Volume vol = sample_blobs(random_blobs(grid, 4, 7, true), grid);
  test_support::Rng r(1993);
  std::vector<ViewRequest> views(3);
  for (auto& v : views) {
    v.direction = r.direction();
    v.up = cross(v.direction, r.direction());
  }
  for (Precision precision : {Precision::single, Precision::double_})
    for (int w = 1; w <= 16; ++w) {
      SpectrumOptions opt = fvr::test_support::test_spectrum_options();
      opt.kernel = w == 1   ? KernelType::nearest
                   : w == 2 ? KernelType::trilinear
                            : (w % 2 ? KernelType::kaiser_bessel : KernelType::hamming_sinc);
      opt.kernel_width = w;
      opt.precision = precision;
      opt.period = 2;  // not chosen view by view from each path's own estimate of the fold
      const Spectrum fourier(vol, opt);
      opt.transform = Transform::hartley;
      const Spectrum hartley(vol, opt);
      const double bound = precision == Precision::single ? 2e-5 : 1e-11;
      for (const auto& req : views) {
        const View view = resolve_view(req, grid);
        EXPECT_LE(cases::relative_error(hartley.project(view), fourier.project(view)), bound)
            << "width " << w << (precision == Precision::single ? " float" : " double");
      }
    }
}

TEST(Hartley, AgainstClosedFormBlobs) {
  const auto c = cases::blob_cases()[1];  // anisotropic voxels in a rotated frame
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.transform = Transform::hartley;
  opt.tolerance = 1e-5;
  const Spectrum sp(sample_blobs(c.blobs, c.grid), opt);
  for (const auto& req : c.views) {
    const View view = resolve_view(req, c.grid);
    EXPECT_LE(cases::relative_error(sp.project(view), blob_projection(c.blobs, view)), 2e-5);
  }
}

TEST(Hartley, SameContinuousTransform) {
  Volume v({11, 9, 14}, {1, 1.5, 0.8}, {2, -3, 1}, cases::rotation({1, 1, 0}, 20));
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0, 1);
  for (float& x : v.data) x = u(rng);
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.precision = Precision::double_;
  const Spectrum fourier(v, opt);
  opt.transform = Transform::hartley;
  const Spectrum hartley(v, opt);
  std::uniform_real_distribution<double> k(-0.3, 0.3);
  double scale = 0;
  for (float x : v.data) scale += x;
  for (int i = 0; i < 50; ++i) {
    const Vec3 eta{k(rng), k(rng), k(rng)};
    EXPECT_LT(std::abs(hartley.transform(eta) - fourier.transform(eta)), 1e-9 * scale);
  }
}

TEST(Hartley, EnergyThresholdIsFourierOnly) {
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.transform = Transform::hartley;
  const Spectrum sp(blob_phantom(32), opt);
  ProjectOptions p;
  p.energy_threshold = 0.01;
  EXPECT_THROW(sp.project(resolve_view({}, sp.geometry()), p), UsageError);
}

// Taps that tie (axis-aligned views, u - W/2 an integer at the origin's row and column) with a
// nonzero edge weight (Kaiser-Bessel at even widths): the Hartley gathers at kappa and -kappa
// take the window of the one with kappa_x >= 0 and its reflection, as the Fourier path does, so
// the two stay within the kernel's own tie differences (measured 9.8e-6 of the peak at width 4,
// 4.6e-7 at 6, in double); each gathering its own window at -kappa differed by 1.1e-4 and
// 5.2e-6.
TEST(Hartley, TiedTapsTakeTheFourierPathsWindow) {
  VolumeGeometry grid;
  grid.size = {33, 30, 35};
  grid.spacing = {0.9, 1.0, 0.8};
  const Volume vol = sample_blobs(random_blobs(grid, 4, 7, true), grid);
  const std::pair<Vec3, Vec3> axes[] = {{{0, 1, 0}, {0, 0, 1}},
                                        {{1, 0, 0}, {0, 0, 1}},
                                        {{0, 0, 1}, {0, 1, 0}},
                                        {{0.3, 0.8, 0.2}, {0, 0, 1}}};
  for (int w : {4, 6}) {
    SpectrumOptions opt = fvr::test_support::test_spectrum_options();
    opt.kernel = KernelType::kaiser_bessel;
    opt.kernel_width = w;
    opt.precision = Precision::double_;
    opt.period = 2;
    const Spectrum fourier(vol, opt);
    opt.transform = Transform::hartley;
    const Spectrum hartley(vol, opt);
    for (const auto& [direction, up] : axes) {
      ViewRequest q;
      q.direction = normalized(direction);
      q.up = normalized(up - dot(up, q.direction) * q.direction);
      const View view = resolve_view(q, grid);
      EXPECT_LE(cases::relative_error(hartley.project(view), fourier.project(view)), 2e-5)
          << "width " << w << ", direction " << direction.x << "," << direction.y << ","
          << direction.z;
    }
  }
}

// Random grids of random voxels (every frequency present, the image's Nyquist row and column
// included), image sizes, views, levels and filters: the Hartley view (its slice resampled in
// tiles of 32 rows by 32 columns, each row with its mirror) equals the Fourier view within a few
// hundred float ulps of the peak. The periods (2-D transform sizes) land anywhere against the
// tiles' edges. FVR_HARTLEY_SEED, FVR_HARTLEY_CASES.
TEST(Hartley, RandomViewsEqualTheFourierPath) {
  using namespace test_support;
  Rng r(static_cast<unsigned long>(env_or("FVR_HARTLEY_SEED", 1993)));
  const long cases = env_or("FVR_HARTLEY_CASES", 12);
  double worst = 0;
  for (long c = 0; c < cases; ++c) {
    Volume vol({r.integer(5, 40), r.integer(5, 40), r.integer(5, 40)},
               {r.uniform(0.7, 1.5), r.uniform(0.7, 1.5), r.uniform(0.7, 1.5)});
    for (float& x : vol.data) x = static_cast<float>(r.uniform(0, 1));
    SpectrumOptions opt = fvr::test_support::test_spectrum_options();
    // (a period given: in tolerance mode each path chooses its own from its slice's boundary,
    // and on noise the two choose periods up to 1.6 times apart, each within the tolerance)
    opt.period = r.uniform(2, 2.6);
    const Spectrum fourier(vol, opt);
    opt.transform = Transform::hartley;
    const Spectrum hartley(vol, opt);
    for (int v = 0; v < 3; ++v) {
      const View view = random_view(r, vol.geometry(), 90);
      ProjectOptions po;
      if (r.chance(0.3)) po.level = 1;
      if (r.chance(0.3)) po.filter = FrequencyFilter::parse("lowpass:0.3", 0);
      const double e = cases::relative_error(hartley.project(view, po), fourier.project(view, po));
      worst = std::max(worst, e);
      EXPECT_LE(e, 2e-5) << "case " << c << ", view " << v << ": " << view.width << "x"
                         << view.height << ", grid " << vol.size[0] << "x" << vol.size[1] << "x"
                         << vol.size[2];
    }
  }
  char text[32];
  std::snprintf(text, sizeof text, "%.2e", worst);
  RecordProperty("worst", text);
}
