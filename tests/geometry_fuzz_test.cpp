// The whole geometry space at random: shapes 1-96 per axis, anisotropic spacings (ratios up to
// 16), rotated and reflected frames, views with roll, image sizes 1-300, pixel spacings
// 0.2-3x the voxel spacing, every kernel and width, both precisions, both transforms,
// levels, filters and energy thresholds. Every render either succeeds with finite pixels or
// fails with a clean fvr::Error; on band-limited blob volumes of the same random geometry the
// error is within the tolerance asked. Seeded and repeatable: FVR_FUZZ_SEED, FVR_FUZZ_CASES.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>

#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;
using namespace fvr::test_support;

namespace {

#ifdef __SANITIZE_ADDRESS__
constexpr long kDefaultCases = 300;
#else
constexpr long kDefaultCases = 2000;
#endif

struct Case {
  VolumeGeometry grid;
  ViewRequest view;
  SpectrumOptions spectrum;
  ProjectOptions project;
  bool exact = false;  // settings from a tolerance, no filter: the blob error is checked
  std::string describe;
};

Case random_case(Rng& r, bool blobs) {
  Case c;
  std::ostringstream d;
  const double base = r.uniform(0.25, 4);
  for (int a = 0; a < 3; ++a) {
    c.grid.spacing[a] = r.chance(0.3) ? base : std::exp(r.uniform(std::log(0.25), std::log(4)));
    c.grid.origin[a] = r.uniform(-50, 50);
  }
  const double min_spacing = c.grid.min_spacing();
  c.view.pixel_spacing = min_spacing * std::exp(r.uniform(std::log(0.2), std::log(3)));
  if (blobs) c.view.pixel_spacing = min_spacing * std::exp(r.uniform(std::log(0.5), std::log(1.5)));
  for (int a = 0; a < 3; ++a) {
    // Blobs need room for 12 standard deviations (resolvable_blobs) on every axis
    const double cells = 12 * std::max(2.2, 1.9 * c.view.pixel_spacing / c.grid.spacing[a]);
    c.grid.size[a] =
        blobs ? static_cast<long>(std::ceil(1.15 * cells)) + r.integer(1, 24) : r.small(1, 96);
  }
  c.grid.direction = random_frame(r);
  d << "grid " << c.grid.size[0] << "x" << c.grid.size[1] << "x" << c.grid.size[2] << " spacing "
    << c.grid.spacing.x << "," << c.grid.spacing.y << "," << c.grid.spacing.z;

  // The view
  // Half the views from the default direction turned by angles, as users ask for them: their
  // vectors carry components that are zero but for rounding
  if (r.chance(0.5)) {
    c.view.direction = r.direction();
    c.view.up = r.direction();
    if (norm(cross(c.view.direction, c.view.up)) < 1e-3) c.view.up = {0.3, 0.1, 1};
  }
  c.view.azimuth = r.chance(0.5) ? r.uniform(-180, 180) : 0;
  c.view.elevation = r.chance(0.5) ? r.uniform(-89, 89) : 0;
  c.view.roll = r.chance(0.5) ? r.uniform(-180, 180) : 0;
  c.view.width = static_cast<int>(r.small(1, 300));
  c.view.height = static_cast<int>(r.small(1, 300));
  if (r.chance(0.3)) {
    // The direction first, then the distance, in statements of their own (as GCC evaluated the
    // one expression they were, whose order is unspecified: the cases stay)
    const Vec3 offset = r.direction();
    c.view.center = c.grid.center() + r.uniform(0, 20) * offset;
  }
  d << "; view " << c.view.direction.x << "," << c.view.direction.y << "," << c.view.direction.z
    << " az " << c.view.azimuth << " el " << c.view.elevation << " roll " << c.view.roll << " ps "
    << c.view.pixel_spacing << " size " << c.view.width << "x" << c.view.height;

  // The settings
  c.spectrum.threads = static_cast<int>(r.integer(1, 3));
  c.spectrum.memory_limit = std::size_t{24} << 20;  // larger requests: refused, cleanly
  c.spectrum.transform = r.chance(0.2) ? Transform::hartley : Transform::fourier;
  if (blobs || r.chance(0.4)) {
    const double tols[] = {0, 1e-3, 1e-4, 1e-5};
    c.spectrum.tolerance = tols[r.integer(0, 3)];
    c.exact = true;
    d << "; tolerance " << c.spectrum.tolerance;
  } else {
    const KernelType kinds[] = {KernelType::nearest, KernelType::trilinear,
                                KernelType::hamming_sinc, KernelType::kaiser_bessel,
                                KernelType::pocs};
    // POCS kernels are designed per width and padding (seconds each): a few fixed pairs
    c.spectrum.kernel = kinds[r.chance(0.05) ? 4 : r.integer(0, 3)];
    const int lo = *c.spectrum.kernel == KernelType::nearest     ? 1
                   : *c.spectrum.kernel == KernelType::trilinear ? 2
                                                                 : 2;
    const int hi = *c.spectrum.kernel == KernelType::nearest     ? 1
                   : *c.spectrum.kernel == KernelType::trilinear ? 2
                   : *c.spectrum.kernel == KernelType::pocs      ? 4
                                                                 : 16;
    c.spectrum.kernel_width = static_cast<int>(r.integer(lo, hi));
    if (*c.spectrum.kernel == KernelType::pocs)
      c.spectrum.oversampling = r.chance(0.5) ? 1.5 : 2;
    else if (r.chance(0.5))
      c.spectrum.oversampling = r.uniform(1, 2.5);
    c.spectrum.precision = r.chance(0.5) ? Precision::single : Precision::double_;
    if (r.chance(0.2)) c.spectrum.period = r.uniform(2, 5);
    d << "; kernel " << to_string(*c.spectrum.kernel) << " w " << c.spectrum.kernel_width << " pad "
      << c.spectrum.oversampling << " " << to_string(*c.spectrum.precision);
  }
  d << " " << to_string(c.spectrum.transform) << " threads " << c.spectrum.threads;
  if (!blobs && r.chance(0.4)) {
    if (r.chance(0.5)) c.project.level = static_cast<int>(r.integer(0, 4));
    if (r.chance(0.5))
      c.project.filter = FrequencyFilter::parse(
          r.chance(0.5) ? "lowpass:" + std::to_string(r.uniform(0.01, 1) / min_spacing)
                        : "highboost:" + std::to_string(r.uniform(0, 3)),
          0.25 / min_spacing);
    if (c.spectrum.transform == Transform::fourier && r.chance(0.5))
      c.project.energy_threshold = r.uniform(0, 0.5);
    c.exact = false;
    d << "; level " << c.project.level << " filter " << c.project.filter.describe() << " energy "
      << c.project.energy_threshold;
  }
  c.describe = d.str();
  return c;
}

// Band-limited blobs for a grid that the image resolves: every standard deviation at least
// 2.2 voxel spacings along its axis and 1.9 pixels (the image's band then holds the blobs'
// spectrum to 1e-8), every centre 6 standard deviations inside the box.
std::vector<GaussianBlob> resolvable_blobs(const VolumeGeometry& g, double ps, Rng& r) {
  std::vector<GaussianBlob> blobs;
  for (int i = 0; i < 3; ++i) {
    std::array<double, 3> sigma{};
    bool fits = true;
    for (int a = 0; a < 3; ++a) {
      sigma[a] = std::max(2.2 * g.spacing[a], 1.9 * ps) * r.uniform(1, 1.3);
      const double room = (g.size[a] - 1) * g.spacing[a] - 12 * sigma[a];
      if (room < 0) fits = false;
    }
    if (!fits) continue;
    Vec3 idx;
    for (int a = 0; a < 3; ++a) {
      const double lo = 6 * sigma[a] / g.spacing[a], hi = (g.size[a] - 1) - lo;
      idx[a] = r.uniform(lo, hi);
    }
    GaussianBlob b;
    b.amplitude = r.uniform(0.5, 2);
    b.mean = g.world(idx);
    const Mat3& D = g.direction;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        double s = 0;
        for (int a = 0; a < 3; ++a) s += D.m[p][a] * sigma[a] * sigma[a] * D.m[q][a];
        b.covariance.m[p][q] = s;
      }
    blobs.push_back(b);
  }
  return blobs;
}

double allowed_error(double tolerance) {
  if (tolerance == 0) return 1e-3;
  return tolerance <= 1e-5 ? 2e-5 : tolerance;
}

struct Outcome {
  long rendered = 0, refused = 0, checked = 0;
  double worst_ratio = 0;  // measured error / allowed, on blobs
};

void run_case(const Case& c, const Volume& vol, const std::vector<GaussianBlob>* blobs,
              Outcome& out) {
  SCOPED_TRACE(c.describe);
  try {
    const View view = resolve_view(c.view, c.grid);
    const Spectrum spectrum(vol, c.spectrum);
    ProjectStats st;
    const Image img = spectrum.project(view, c.project, &st);
    ASSERT_EQ(img.width, view.width);
    ASSERT_EQ(img.height, view.height);
    for (float p : img.pixels) ASSERT_TRUE(std::isfinite(p)) << "a pixel is " << p;
    ++out.rendered;
    if (blobs && c.exact) {
      // Relative to the projection's peak over the whole plane (the line through a blob's
      // mean), not the image's: a cropped image may see only faint tails
      const Image truth = blob_projection(*blobs, view);
      double err = 0, peak = 0;
      for (std::size_t i = 0; i < img.pixels.size(); ++i)
        err = std::max(err, std::abs(static_cast<double>(img.pixels[i]) - truth.pixels[i]));
      for (const GaussianBlob& b : *blobs)
        peak = std::max(peak,
                        blob_line_integral(*blobs, b.mean - 1e3 * view.direction, view.direction));
      const double ratio = err / peak / allowed_error(c.spectrum.tolerance);
      EXPECT_LE(ratio, 1) << "error " << err / peak << " at tolerance " << c.spectrum.tolerance;
      out.worst_ratio = std::max(out.worst_ratio, ratio);
      ++out.checked;
    }
  } catch (const Error& e) {
    // A clean refusal (too much memory, an impossible request): fine, and named
    ++out.refused;
    const std::string what = e.what();
    EXPECT_FALSE(what.empty());
  }
  // Anything else (an internal invariant, std::bad_alloc, a standard-library error) escapes
  // and fails the test with its message.
}

}  // namespace

TEST(GeometryFuzz, EveryCaseRendersOrFailsCleanly) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_FUZZ_SEED", 20261215));
  const long cases = env_or("FVR_FUZZ_CASES", kDefaultCases);
  Rng r(seed);
  Outcome out;
  for (long i = 0; i < cases && !HasFailure(); ++i) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", case " + std::to_string(i));
    const Case c = random_case(r, false);
    Volume vol(c.grid.size, c.grid.spacing, c.grid.origin, c.grid.direction);
    for (float& v : vol.data) v = static_cast<float>(r.uniform(-1, 1));
    const auto t0 = std::chrono::steady_clock::now();
    run_case(c, vol, nullptr, out);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (std::getenv("FVR_FUZZ_SLOW") && ms > 100)
      std::printf("slow %.0f ms: %s\n", ms, c.describe.c_str());
  }
  std::printf("[ fuzz ] seed %lu: %ld cases, %ld rendered, %ld refused cleanly\n", seed, cases,
              out.rendered, out.refused);
  EXPECT_GT(out.rendered, cases / 2);
}

TEST(GeometryFuzz, BlobsWithinTheToleranceAtRandomGeometry) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_FUZZ_SEED", 20261215)) + 1;
  const long cases = env_or("FVR_FUZZ_CASES", kDefaultCases) / 10 + 1;
  Rng r(seed);
  Outcome out;
  for (long i = 0; i < cases && !HasFailure(); ++i) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", case " + std::to_string(i));
    const Case c = random_case(r, true);
    const View view = resolve_view(c.view, c.grid);
    const auto blobs = resolvable_blobs(c.grid, view.pixel_spacing, r);
    if (blobs.empty()) continue;
    const Volume vol = sample_blobs(blobs, c.grid);
    run_case(c, vol, &blobs, out);
  }
  std::printf("[ fuzz ] seed %lu: %ld blob cases, %ld checked, worst error %.2f of the allowed\n",
              seed, cases, out.checked, out.worst_ratio);
  EXPECT_GT(out.checked, cases * 3 / 4);
}

// The reported crashes: strongly anisotropic grids at views turned by angles, whose slice rows
// pass beyond the Nyquist box while a step component is zero but for rounding.
TEST(GeometryFuzz, ReportedAnisotropicCrashesRender) {
  struct Reported {
    std::array<std::int64_t, 3> size;
    Vec3 spacing;
    double azimuth, elevation, tolerance;
  };
  for (const Reported& c : {Reported{{57, 81, 77}, {0.3, 1, 4}, -151.255, -11.125, 1e-5},
                            Reported{{82, 88, 85}, {0.3, 2.5, 4}, -97.129, -39.347, 0},
                            Reported{{64, 64, 44}, {0.625, 0.625, 2.5}, 30, 15, 0}}) {
    Rng r(7);
    Volume vol(c.size, c.spacing);
    for (float& v : vol.data) v = static_cast<float>(r.uniform(0, 1));
    SpectrumOptions opt;
    opt.tolerance = c.tolerance;
    opt.period = 2;  // the crash is in the resampler, whatever the period
    const Spectrum spectrum(vol, opt);
    ViewRequest req;
    req.azimuth = c.azimuth;
    req.elevation = c.elevation;
    req.width = req.height = 64;
    const Image img = spectrum.project(resolve_view(req, spectrum.geometry()));
    double sum = 0;
    for (float p : img.pixels) {
      ASSERT_TRUE(std::isfinite(p));
      sum += p;
    }
    EXPECT_GT(sum, 0);
  }
}
