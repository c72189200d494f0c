// The period of a view's slice chosen for the tolerance (docs/math.md, "The period"): volumes
// whose spectrum is negligible at its Nyquist faces (band-limited blobs) render at a period of
// about the image, without the margin for tails they do not have, and still meet the tolerance
// against the closed-form projections; volumes cut at their borders keep the margin of twice
// the volume's side; a slice whose boundary turns out larger than predicted renders again at
// the settings' period. FVR_PERIOD_SEED, FVR_PERIOD_CASES.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <new>
#include <vector>

#include "blob_cases.h"
#include "core/period.h"
#include "core/shell_peaks.h"
#include "core/spectrum_grid.h"
#include "core/taps.h"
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

// Every sample of a row counts in the shell of its radius or an outer one, never an inner one:
// the peaks beyond a radius bound every sample at that radius or more.
TEST(ShellPeaks, EverySampleCountsInItsShellOrAnOuterOne) {
  Rng r(static_cast<unsigned long>(env_or("FVR_PERIOD_SEED", 1993)));
  const long cases = env_or("FVR_PERIOD_CASES", 40) * 50;
  for (long c = 0; c < cases; ++c) {
    const long Mx = r.integer(2, 400);
    const double ry = r.uniform(0, 0.5), rz = r.uniform(0, 0.5);
    const long count = Mx / 2 + 1, hot = r.integer(0, count - 1);
    detail::ShellPeaks p;
    p.add_row(ry * ry + rz * rz, Mx, count, [&](long x) { return x == hot ? 4.0 : 0.0; });
    const double u = static_cast<double>(hot) / Mx;
    const double radius = std::sqrt(u * u + ry * ry + rz * rz);
    ASSERT_EQ(p.beyond(radius), 2) << "Mx " << Mx << " x " << hot << " r " << radius;
    // and nothing in the shells inside it
    for (int b = 0; b < detail::ShellPeaks::shell(radius); ++b) ASSERT_EQ(p.peak2[b], 0);
  }
}

// Band-limited blobs at random geometry and views: the default tolerance (1e-3) and 1e-4, both
// precisions. The image is within the tolerance of the closed-form projection, the slice's own
// estimate of its fold within the target, and at 1e-3 the period shorter than twice the
// volume's side (the settings' factor) for most views.
TEST(Period, BandLimitedBlobsRenderAtAShortPeriodWithinTheTolerance) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_PERIOD_SEED", 1993));
  const long cases = env_or("FVR_PERIOD_CASES", 40);
  Rng r(seed);
  long shorter = 0, checked = 0, at_default = 0;
  double worst = 0;
  for (long c = 0; c < cases && !HasFailure(); ++c) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", case " + std::to_string(c));
    const VolumeGeometry g = random_grid(r);
    const std::vector<GaussianBlob> blobs = resolved_blobs(r, g);
    SpectrumOptions opt = fvr::test_support::lattice_options();
    opt.tolerance = r.chance(0.5) ? 0 : (r.chance(0.5) ? 1e-3 : 1e-4);
    if (opt.tolerance == 0 && r.chance(0.5)) opt.precision = Precision::double_;
    opt.threads = static_cast<int>(r.integer(1, 2));
    const Spectrum spectrum(sample_blobs(blobs, g), opt);
    const double allowed = opt.tolerance > 0 ? opt.tolerance : 1e-3;
    for (int k = 0; k < 2; ++k) {
      const View view = whole_view(r, g);
      ProjectStats st;
      const Image img = spectrum.project(view, {}, &st);
      const double e = cases::relative_error(img, blob_projection(blobs, view));
      EXPECT_LE(e, allowed) << g.size[0] << "x" << g.size[1] << "x" << g.size[2] << " view "
                            << view.width << "x" << view.height << " period " << st.period;
      EXPECT_LE(st.fold_estimate, allowed);
      worst = std::max(worst, e / allowed);
      ++checked;
      if (allowed == 1e-3) {
        ++at_default;
        if (st.period < 2 * side_of(g) * (1 - 1e-9)) ++shorter;
      }
    }
  }
  std::printf(
      "[ period ] seed %lu: %ld views, %ld of the %ld at 1e-3 at a period below twice the "
      "side, worst error %.2f of the tolerance\n",
      seed, checked, shorter, at_default, worst);
  EXPECT_EQ(checked, 2 * cases);
  EXPECT_GE(shorter, at_default * 3 / 4);
}

// The factor a view starts at, from the spectrum grid the default options build for `v`.
double first_factor(const Volume& v, const View& view,
                    const SpectrumOptions& opt = fvr::test_support::lattice_options()) {
  Settings settings;
  const Kernel kernel = detail::resolve_kernel(opt, settings);
  const auto grid = detail::build_spectrum_grid<float, float>(v.geometry(), v.data.data(), kernel,
                                                              settings, 2, opt);
  return detail::first_period_factor(grid->peaks, std::pow(detail::kernel_l1(kernel), 3),
                                     kernel.width(), grid->padded, settings.precision, v.geometry(),
                                     view, {}, settings.period, detail::period_target(opt));
}

// A volume cut at its borders (white noise, non-zero to the edges) carries its energy to the
// Nyquist faces: every view starts at the settings' margin, a period of twice the side, and
// keeps it. So do blobs whose image crops their projection (its peak is not the projection's),
// blobs in a frame that is not orthonormal, and a period given with the tolerance.
TEST(Period, CutBordersCropsAndGivenPeriodsKeepTheirMargin) {
  Rng r(static_cast<unsigned long>(env_or("FVR_PERIOD_SEED", 1993)) + 1);
  for (int c = 0; c < 4; ++c) {
    SCOPED_TRACE("case " + std::to_string(c));
    const VolumeGeometry g = random_grid(r);
    Volume noise(g.size, g.spacing, g.origin, g.direction);
    for (float& x : noise.data) x = static_cast<float>(r.uniform(0, 1));
    const Volume blobs = sample_blobs(resolved_blobs(r, g), g);
    const Spectrum spectrum(noise, fvr::test_support::lattice_options());
    const View view = whole_view(r, g);
    EXPECT_LT(first_factor(blobs, view), 2);  // the same view of blobs starts below
    EXPECT_EQ(first_factor(noise, view), 2);
    ProjectStats st;
    spectrum.project(view, {}, &st);
    EXPECT_GE(st.period, 2 * side_of(g) * (1 - 1e-9));

    View cropped = view;
    cropped.width = cropped.height = 12;
    EXPECT_EQ(first_factor(blobs, cropped), 2);

    SpectrumOptions given = fvr::test_support::lattice_options();
    given.period = 3;
    given.tolerance = 1e-3;
    Spectrum(blobs, given).project(view, {}, &st);
    EXPECT_GE(st.period, 3 * side_of(g) * (1 - 1e-9));

    Volume sheared = blobs;
    Mat3 d = g.direction;
    for (int i = 0; i < 3; ++i) d.m[i][0] *= 1.1;  // (a world axis 1.1 voxels long)
    sheared.direction = d;
    EXPECT_EQ(first_factor(sheared, whole_view(r, sheared.geometry())), 2);
  }
}

// Views whose pixels sit on the voxel grid along both image axes (a volume's own axis views)
// fold nothing onto the image: every copy the period makes lies on voxel positions outside the
// volume, where the projection is zero. So white noise cut at its borders, whose boundary
// estimate grows every other view, keeps its first period there at every tolerance, within the
// tolerance of the exact voxel sums. The same views half a voxel off the grid, and depth cued,
// do fold.
TEST(Period, ViewsOnTheVoxelGridKeepTheirFirstPeriodAndTheVoxelSums) {
  const cases::NoiseCase c = cases::noise_case();
  const double side = side_of(c.volume.geometry());
  for (const double tol : {1e-3, 1e-4, 1e-5}) {
    SpectrumOptions opt = fvr::test_support::lattice_options();
    opt.tolerance = tol;
    const Spectrum spectrum(c.volume, opt);
    for (std::size_t i = 0; i < c.views.size(); ++i) {
      SCOPED_TRACE("tolerance " + std::to_string(tol) + ", axis view " + std::to_string(i));
      EXPECT_FALSE(detail::period_folds(c.volume.geometry(), c.views[i], false));
      ProjectStats st;
      const Image img = spectrum.project(c.views[i], {}, &st);
      EXPECT_EQ(st.fold_estimate, 0);
      EXPECT_TRUE(st.tolerance_met);
      EXPECT_LE(st.period, 2.5 * side);
      EXPECT_LE(cases::relative_error(img, c.truth[i]), tol <= 1e-5 ? 2e-5 : tol);  // CONVENTIONS
      View off = c.views[i];
      off.center = off.center + 0.5 * c.volume.spacing.x * off.right;
      EXPECT_TRUE(detail::period_folds(c.volume.geometry(), off, false));
      spectrum.project(off, {}, &st);
      EXPECT_GT(st.fold_estimate, 0);
      EXPECT_TRUE(detail::period_folds(c.volume.geometry(), c.views[i], true));  // lit
      View rolled = c.views[i];
      rolled.right = normalized(rolled.right + 1e-3 * rolled.up);
      rolled.up = normalized(cross(rolled.right, rolled.direction));
      EXPECT_TRUE(detail::period_folds(c.volume.geometry(), rolled, false));
    }
  }
}

// The period search: a first render at a shorter period whose slice shows a fold above the
// target renders again at the settings' factor (and grows from there); one within the target
// is kept; filtered views keep the period they start at.
TEST(Period, AFoldAboveTheTargetRendersAgainAtTheSettingsFactor) {
  VolumeGeometry g;
  g.size = {32, 32, 32};
  View view;
  view.width = view.height = 40;
  for (const double first_fold : {1e-2, 1e-4}) {
    for (const bool filtered : {false, true}) {
      std::vector<double> asked;
      const detail::ViewRender render = [&](double factor, ProjectStats& st) {
        asked.push_back(factor);
        st = ProjectStats{};
        st.period = factor * 32;
        st.fold_estimate = asked.size() == 1 ? first_fold : 1e-5;
        return Image(view.width, view.height, 1);
      };
      ProjectOptions po;
      if (filtered) po.filter = FrequencyFilter::parse("lowpass:0.2", 0);
      ProjectStats st;
      detail::project_for_tolerance(render, view, po, 1.2, 2, 1e-3, Precision::single, 0, g, st);
      const bool again = first_fold > 1e-3 && !filtered;
      ASSERT_EQ(asked.size(), again ? 2u : 1u) << first_fold << (filtered ? " filtered" : "");
      EXPECT_EQ(asked[0], 1.2);
      if (again) {
        EXPECT_EQ(asked[1], 2);
        EXPECT_EQ(st.period, 64);
        EXPECT_TRUE(st.tolerance_met);
      }
    }
  }
}

// The growth renders again while the estimate stays above the target, each time at a longer
// period than the last, and stops short (tolerance_met false) at 64 sides, where every longer
// period is beyond the memory limit or fails to allocate, or after four steps. The estimates below
// fall more slowly than the square of the period that one step assumes, like a boundary sample that
// rises with the period (docs/math.md, "The period").
TEST(Period, TheGrowthRendersAgainWhileTheEstimateStaysAboveTheTarget) {
  VolumeGeometry g;
  g.size = {32, 32, 32};
  View view;
  view.width = view.height = 40;
  struct Case {
    const char* name;
    double power;       // the estimate is 1e-2 (2 / factor)^power
    double memory_cap;  // factors beyond it throw MemoryError (or, with bad_alloc, that)
    std::size_t renders;
    bool met;
    bool bad_alloc;
  };
  for (const Case c : {Case{"falls as the 1.5th power", 1.5, 1e9, 4, true, false},
                       Case{"never falls: stops at 64 sides", 0, 1e9, 4, false, false},
                       Case{"falls as the square root: four steps", 0.5, 1e9, 5, false, false},
                       Case{"beyond 5 sides no memory", 2, 5, 0, false, false},
                       Case{"beyond 5 sides the allocation fails", 2, 5, 0, false, true}}) {
    SCOPED_TRACE(c.name);
    std::vector<double> done;  // the factors rendered
    const detail::ViewRender render = [&](double factor, ProjectStats& st) {
      if (factor > c.memory_cap) {
        if (c.bad_alloc) throw std::bad_alloc();
        throw detail::MemoryError("beyond the test's memory");
      }
      done.push_back(factor);
      st = ProjectStats{};
      st.period = factor * 32;
      st.fold_estimate = 1e-2 * std::pow(2 / factor, c.power);
      Image img(view.width, view.height, 1);
      img.pixels[0] = static_cast<float>(factor);
      return img;
    };
    ProjectStats st;
    const Image img =
        detail::project_for_tolerance(render, view, {}, 2, 2, 1e-3, Precision::single, 0, g, st);
    ASSERT_FALSE(done.empty());
    for (std::size_t i = 1; i < done.size(); ++i) EXPECT_GT(done[i], done[i - 1] * 1.01) << i;
    if (c.renders > 0) {
      EXPECT_EQ(done.size(), c.renders);
    }
    EXPECT_EQ(st.tolerance_met, c.met);
    EXPECT_EQ(st.tolerance_met, st.fold_estimate <= 1e-3);
    EXPECT_DOUBLE_EQ(st.period, done.back() * 32);  // the stats are the image's
    EXPECT_EQ(img.pixels[0], static_cast<float>(done.back()));
    if (c.power == 0) {
      EXPECT_DOUBLE_EQ(done.back(), 64);
    }
    if (c.memory_cap < 64) {
      EXPECT_LE(done.back(), c.memory_cap);
      EXPECT_GT(done.back(), 4.9);  // halved towards the last period, not dropped
    }
  }
}
