// The Hartley path (real 3-D and 2-D Hartley transforms) renders the same images as the Fourier
// path, and its spectrum is the same continuous transform.
#include <gtest/gtest.h>

#include <random>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"

using namespace fvr;

TEST(Hartley, ImagesEqualTheFourierPath) {
  double worst = 0;
  for (const auto& c : cases::blob_cases()) {
    const Volume vol = sample_blobs(c.blobs, c.grid);
    SpectrumOptions opt;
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

TEST(Hartley, AgainstClosedFormBlobs) {
  const auto c = cases::blob_cases()[1];  // anisotropic voxels in a rotated frame
  SpectrumOptions opt;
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
  SpectrumOptions opt;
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
  SpectrumOptions opt;
  opt.transform = Transform::hartley;
  const Spectrum sp(blob_phantom(32), opt);
  ProjectOptions p;
  p.energy_threshold = 0.01;
  EXPECT_THROW(sp.project(resolve_view({}, sp.geometry()), p), UsageError);
}
