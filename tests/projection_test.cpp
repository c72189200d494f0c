// Projections against analytic truth: closed-form line integrals of band-limited Gaussian
// blobs (oblique views, anisotropic blobs and voxels, odd and even shapes, cropped fields of
// view), and exact voxel sums for axis-aligned views of arbitrary volumes.
#include <gtest/gtest.h>

#include <random>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;

namespace {

// Worst error over every blob case and view.
double worst_blob_error(const SpectrumOptions& opt) {
  return cases::worst_blob_error(cases::blob_cases(), opt);
}

Volume random_volume(std::array<std::int64_t, 3> n, Vec3 spacing, unsigned seed) {
  Volume v(n, spacing, {-4, 7, 1.5});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  for (float& x : v.data) x = u(rng);
  return v;
}

// Error of the axis view (sign +1 or -1) against exact voxel sums.
double axis_error(const Spectrum& sp, const Volume& v, int axis, int sign) {
  const View view = cases::axis_view(v, axis, sign);
  return cases::relative_error(sp.project(view), cases::voxel_sums(v, view, axis));
}

}  // namespace

TEST(Projection, BlobsDefaultSettings) {
  const double e = worst_blob_error({});
  EXPECT_LE(e, 1e-3);
  RecordProperty("error", std::to_string(e));
}

TEST(Projection, BlobsTolerance1e4) {
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.tolerance = 1e-4;
  EXPECT_LE(worst_blob_error(opt), 1e-4);
}

TEST(Projection, BlobsTolerance1e5) {
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.tolerance = 1e-5;
  EXPECT_LE(worst_blob_error(opt), 2e-5);
}

TEST(Projection, BlobsDoublePrecisionReachesFloatVoxelLimit) {
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.kernel_width = 9;
  opt.precision = Precision::double_;
  EXPECT_LE(worst_blob_error(opt), 5e-7);
}

TEST(Projection, TrilinearIsWorseThanKaiserBessel) {
  // The paper's section 5.2.4 example kernel, premultiplied: usable but not below a grey level.
  SpectrumOptions opt = fvr::test_support::test_spectrum_options();
  opt.kernel = KernelType::trilinear;
  const double e = worst_blob_error(opt);
  EXPECT_LE(e, 2e-2);
  EXPECT_GT(e, worst_blob_error({}));
}

TEST(Projection, AxisAlignedViewsAreExactVoxelSums) {
  // Not band-limited, non-zero borders: exact only because the period is whole pixels and
  // pixel centres sit on voxel centres.
  const Volume v = random_volume({19, 24, 13}, {1, 1, 1}, 3);
  const Spectrum def(v, fvr::test_support::test_spectrum_options());
  SpectrumOptions coarse = fvr::test_support::test_spectrum_options();
  coarse.tolerance = 1e-3;
  const Spectrum tol3(v, coarse);
  SpectrumOptions fine = fvr::test_support::test_spectrum_options();
  fine.tolerance = 1e-5;
  const Spectrum tight(v, fine);
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      // White noise with non-zero borders is the hardest volume for the kernel: the default
      // (tuned for 1e-3 on band-limited and real volumes) reaches 2e-3 here; --tolerance,
      // calibrated on this case, holds.
      EXPECT_LE(axis_error(def, v, axis, sign), 2e-3) << "axis " << axis << " sign " << sign;
      EXPECT_LE(axis_error(tol3, v, axis, sign), 1e-3) << "axis " << axis << " sign " << sign;
      EXPECT_LE(axis_error(tight, v, axis, sign), 2e-5) << "axis " << axis << " sign " << sign;
    }
}

TEST(Projection, AnisotropicVoxelsAlongTheRay) {
  // Spacing 2.5 along y: the voxel sum is scaled by the spacing along the ray.
  const Volume v = random_volume({16, 11, 14}, {1, 2.5, 1}, 8);
  const Spectrum sp(v, fvr::test_support::test_spectrum_options());
  EXPECT_LE(axis_error(sp, v, 1, 1), 1e-3);
}

TEST(Projection, EvenImageCentreLiesBetweenPixels) {
  // One round blob at the volume centre: an even image has its four central pixels equal.
  const VolumeGeometry g{{40, 40, 40}, {1, 1, 1}, {0, 0, 0}, Mat3{}};
  GaussianBlob b;
  b.mean = g.center();
  b.covariance.m = {{{9, 0, 0}, {0, 9, 0}, {0, 0, 9}}};
  const Spectrum sp(sample_blobs({b}, g), fvr::test_support::test_spectrum_options());
  ViewRequest req;
  req.width = 20;
  req.height = 20;
  const Image img = sp.project(resolve_view(req, g));
  EXPECT_NEAR(img.at(9, 9), img.at(10, 10), 1e-4 * img.at(9, 9));
  EXPECT_NEAR(img.at(9, 10), img.at(10, 9), 1e-4 * img.at(9, 9));
  EXPECT_GT(img.at(9, 9), img.at(8, 9));
}

TEST(Projection, RowsGoDownTheUpVector) {
  // A blob above the centre (+z) appears in the upper half; one at +x on the right.
  const VolumeGeometry g{{40, 40, 40}, {1, 1, 1}, {0, 0, 0}, Mat3{}};
  GaussianBlob up, right;
  up.mean = g.center() + Vec3{0, 0, 10};
  right.mean = g.center() + Vec3{10, 0, 0};
  up.covariance.m = right.covariance.m = {{{6, 0, 0}, {0, 6, 0}, {0, 0, 6}}};
  const Spectrum sp(sample_blobs({up, right}, g), fvr::test_support::test_spectrum_options());
  const Image img = sp.project(resolve_view({}, g));
  // Pixel centres: column a at x = a - 19.5 + 19.5, row b at z = 19.5 - b + ... (default view).
  EXPECT_GT(img.at(20, 10), 10 * img.at(20, 29));  // top row band bright
  EXPECT_GT(img.at(30, 20), 10 * img.at(10, 20));  // right side bright
}

TEST(Projection, RejectsEmptyImage) {
  const Spectrum sp(blob_phantom(32), fvr::test_support::test_spectrum_options());
  View v = resolve_view({}, sp.geometry());
  v.width = 0;
  EXPECT_THROW(sp.project(v), UsageError);
}

TEST(Projection, RefusesHugeImageBeforeAllocating) {
  const Spectrum sp(blob_phantom(32), fvr::test_support::test_spectrum_options());
  View v = resolve_view({}, sp.geometry());
  v.width = 2000000;
  v.height = 2000000;
  try {
    sp.project(v);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs"), std::string::npos) << e.what();
  }
}

TEST(Projection, CoarsePixelsLowPassInsteadOfAliasing) {
  // A Gaussian-windowed cosine of 0.4 cycles per voxel along x. Pixels of two voxels can only
  // carry 0.25 cycles per voxel: the coarse image must be empty (an aliasing renderer would
  // show the pattern at 0.1 cycles), while one-voxel pixels show it at full strength.
  const VolumeGeometry g{{48, 48, 48}, {1, 1, 1}, {0, 0, 0}, Mat3{}};
  Volume v(g.size, g.spacing);
  const double c = 23.5, sigma = 5;
  for (int k = 0; k < 48; ++k)
    for (int j = 0; j < 48; ++j)
      for (int i = 0; i < 48; ++i) {
        const double r2 = (i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c);
        v.at(i, j, k) = static_cast<float>(std::cos(2 * M_PI * 0.4 * (i - c)) *
                                           std::exp(-r2 / (2 * sigma * sigma)));
      }
  const Spectrum sp(v, fvr::test_support::test_spectrum_options());
  ViewRequest req;
  req.pixel_spacing = 1;
  const Image fine = sp.project(resolve_view(req, g));
  req.pixel_spacing = 2;
  const Image coarse = sp.project(resolve_view(req, g));
  double fine_max = 0, coarse_max = 0;
  for (float p : fine.pixels) fine_max = std::max(fine_max, double(std::abs(p)));
  for (float p : coarse.pixels) coarse_max = std::max(coarse_max, double(std::abs(p)));
  EXPECT_GT(fine_max, 5.0);  // sqrt(2 pi) sigma at the centre: 12.5
  EXPECT_LT(coarse_max, 1e-3 * fine_max);
}
