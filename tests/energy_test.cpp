// Energy thresholding: 0 is exact; raising it skips more of the slice, and the error grows
// with it and stays within the bound the projection reports.
#include <gtest/gtest.h>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;

TEST(EnergyThreshold, ZeroIsExact) {
  const auto c = cases::blob_cases()[0];
  const Spectrum sp(sample_blobs(c.blobs, c.grid), fvr::test_support::test_spectrum_options());
  const View view = resolve_view(c.views[1], c.grid);
  ProjectOptions opt;
  opt.energy_threshold = 0;
  ProjectStats stats;
  const Image a = sp.project(view), b = sp.project(view, opt, &stats);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(stats.skipped_fraction, 0);
  EXPECT_EQ(stats.error_bound, 0);
}

namespace {

void check_thresholds(int width) {
  const auto c = cases::blob_cases()[0];
  SpectrumOptions so = fvr::test_support::test_spectrum_options();
  so.kernel_width = width;
  const Spectrum sp(sample_blobs(c.blobs, c.grid), so);
  const View view = resolve_view(c.views[1], c.grid);
  const Image exact = sp.project(view);
  double last_skip = 0, last_err = 0;
  for (double t : {1e-9, 1e-7, 1e-5, 1e-3, 1e-1}) {
    ProjectOptions opt;
    opt.energy_threshold = t;
    ProjectStats stats;
    const Image img = sp.project(view, opt, &stats);
    const double err = cases::relative_error(img, exact);
    EXPECT_GT(stats.skipped_fraction, last_skip) << "T=" << t;
    EXPECT_GE(err, last_err) << "T=" << t;
    EXPECT_LE(err, stats.error_bound) << "T=" << t;
    last_skip = stats.skipped_fraction;
    last_err = err;
  }
  EXPECT_GT(last_skip, 0.5);  // blobs: most of the band holds almost no energy
  EXPECT_GT(last_err, 1e-4);
}

}  // namespace

TEST(EnergyThreshold, SkipsMoreAndErrsMoreWithinTheBound) {
  // The default width, and 12, whose resampler reads the width at run time (width_dispatch.h)
  for (int width : {0, 12}) {
    SCOPED_TRACE("kernel width " + std::to_string(width));
    check_thresholds(width);
  }
}

TEST(EnergyThreshold, RejectsBadFractions) {
  const Spectrum sp(blob_phantom(32), fvr::test_support::test_spectrum_options());
  const View view = resolve_view({}, sp.geometry());
  for (double t : {-0.1, 1.0, 2.0}) {
    ProjectOptions opt;
    opt.energy_threshold = t;
    EXPECT_THROW(sp.project(view, opt), UsageError) << t;
  }
}
