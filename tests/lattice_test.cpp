// The lattice (docs/math.md, "The lattice"): the paper's rule, the slice sampled at a fixed
// period of twice the volume's side (or the one given). It bounds no error, so it reports the
// tolerance as not met; on band-limited volumes (blobs) it is within the default tolerance of
// the closed-form projections, and on a volume's own axis views it is the voxel sums whatever
// the volume holds. FVR_PERIOD_SEED, FVR_PERIOD_CASES.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <new>
#include <vector>

#include "blob_cases.h"
#include "core/resample/spectrum_grid.h"
#include "core/view/period.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;
using test_support::env_or;
using test_support::random_frame;
using test_support::Rng;

namespace {

// The largest side of a volume (world units): the period factor's unit.
double side_of(const VolumeGeometry& g) {
  return detail::largest_side(g);
}

// A random grid of 36 to 56 voxels per axis, spacings 0.7 to 1.6, in a random frame.
VolumeGeometry random_grid(Rng& r) {
  VolumeGeometry g;
  for (int a = 0; a < 3; ++a) {
    g.size[a] = r.integer(36, 56);
    g.spacing[a] = r.uniform(0.7, 1.6);
  }
  g.origin = {r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5)};
  g.direction = random_frame(r);
  return g;
}

// A view holding the whole projection (so that its peak is the projection's), pixels 0.8 to
// 1.1 times the finest voxel spacing.
View whole_view(Rng& r, const VolumeGeometry& g) {
  const double ps = g.min_spacing() * r.uniform(0.8, 1.1);
  return test_support::whole_view(r, g, ps);
}

// One to five blobs the grid and the image resolve: standard deviations 2.2 to 2.9 voxel
// spacings along the grid's axes (the image's pixels are at most 1.1 times the finest spacing),
// centres 6 standard deviations inside.
std::vector<GaussianBlob> resolved_blobs(Rng& r, const VolumeGeometry& g) {
  std::vector<GaussianBlob> blobs(static_cast<std::size_t>(r.integer(1, 5)));
  for (GaussianBlob& b : blobs) {
    Vec3 sigma, idx;
    for (int a = 0; a < 3; ++a) {
      sigma[a] = 2.2 * g.spacing[a] * r.uniform(1, 1.3);
      const double lo = 6 * sigma[a] / g.spacing[a];
      idx[a] = r.uniform(lo, static_cast<double>(g.size[a] - 1) - lo);
    }
    b.amplitude = r.uniform(0.5, 2);
    b.mean = g.world(idx);
    const Mat3& D = g.direction;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        b.covariance.m[p][q] = 0;
        for (int a = 0; a < 3; ++a)
          b.covariance.m[p][q] += D.m[p][a] * sigma[a] * sigma[a] * D.m[q][a];
      }
  }
  return blobs;
}

}  // namespace

// Band-limited blobs at random geometry and views, both precisions: within the default
// tolerance of the closed-form projection at the settings' period (twice the side) or one given,
// and the tolerance reported as not met (the lattice bounds none) unless none was asked.
TEST(Lattice, BandLimitedBlobsAtTheFixedPeriodWithinTheDefaultTolerance) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_PERIOD_SEED", 1993));
  const long cases = env_or("FVR_PERIOD_CASES", 30);
  Rng r(seed);
  double worst = 0;
  for (long c = 0; c < cases && !HasFailure(); ++c) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", case " + std::to_string(c));
    const VolumeGeometry g = random_grid(r);
    const std::vector<GaussianBlob> blobs = resolved_blobs(r, g);
    SpectrumOptions opt = fvr::test_support::lattice_options();
    const bool given = r.chance(0.3);
    if (given) {
      opt.kernel = KernelType::kaiser_bessel;
      opt.kernel_width = 6;
      opt.period = r.uniform(2, 3);
    }
    if (r.chance(0.5)) opt.precision = Precision::double_;
    opt.threads = static_cast<int>(r.integer(1, 2));
    const Spectrum spectrum(sample_blobs(blobs, g), opt);
    const double factor = given ? opt.period : 2;
    for (int k = 0; k < 2; ++k) {
      const View view = whole_view(r, g);
      ProjectStats st;
      const Image img = spectrum.project(view, {}, &st);
      const double e = cases::relative_error(img, blob_projection(blobs, view));
      EXPECT_LE(e, 1e-3) << g.size[0] << "x" << g.size[1] << "x" << g.size[2] << " view "
                         << view.width << "x" << view.height << " period " << st.period;
      EXPECT_GE(st.period, factor * side_of(g) * (1 - 1e-9));
      EXPECT_EQ(st.tolerance_met, given);
      worst = std::max(worst, e);
    }
  }
  std::printf("[ lattice ] seed %lu: worst error %.2e\n", seed, worst);
}

// A volume's own axis views (pixels on the voxel grid along both image axes): every copy the
// period makes lies on voxel positions outside the volume, where the band-limited projection is
// zero, so white noise cut at its borders renders as its voxel sums at the settings' period.
TEST(Lattice, AxisViewsOfNoiseAreTheVoxelSums) {
  const cases::NoiseCase c = cases::noise_case();
  SpectrumOptions opt = fvr::test_support::lattice_options();
  opt.tolerance = 1e-5;
  const Spectrum spectrum(c.volume, opt);
  for (std::size_t i = 0; i < c.views.size(); ++i) {
    SCOPED_TRACE("axis view " + std::to_string(i));
    EXPECT_LE(cases::relative_error(spectrum.project(c.views[i]), c.truth[i]), 2e-5);
  }
}
