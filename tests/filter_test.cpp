// Frequency-domain filters and progressive refinement against independent computations: a
// plain 2-D FFT of the unfiltered image, and closed-form projections of widened blobs.
#include <fftw3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

using namespace fvr;

namespace {

struct Fixture {
  VolumeGeometry grid{{48, 48, 48}, {1, 1, 1}, {0, 0, 0}, Mat3{}};
  std::vector<GaussianBlob> blobs = random_blobs(grid, 5, 21, true);
  Spectrum spectrum{sample_blobs(blobs, grid), fvr::test_support::test_spectrum_options()};
  View view;
  Fixture() {
    ViewRequest r;
    r.direction = {0.4, 1, -0.3};
    r.up = {0.1, 0.2, 1};
    r.width = 100;  // holds the whole projection with a wide margin
    r.height = 96;
    view = resolve_view(r, grid);
  }
};

// The image filtered by H(eta_1, eta_2) through a complex 2-D FFT of the image itself.
template <typename H>
Image filter_by_fft(const Image& img, H response) {
  const int w = img.width, h = img.height;
  std::vector<std::complex<double>> a(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = img.pixels[i];
  auto* p = reinterpret_cast<fftw_complex*>(a.data());
  fftw_plan fwd = fftw_plan_dft_2d(h, w, p, p, FFTW_FORWARD, FFTW_ESTIMATE);
  fftw_plan inv = fftw_plan_dft_2d(h, w, p, p, FFTW_BACKWARD, FFTW_ESTIMATE);
  fftw_execute(fwd);
  for (int b = 0; b < h; ++b)
    for (int c = 0; c < w; ++c) {
      const int kc = c <= w / 2 ? c : c - w, kb = b <= h / 2 ? b : b - h;
      a[static_cast<std::size_t>(b) * w + c] *=
          response(kc / (w * img.pixel_spacing), kb / (h * img.pixel_spacing));
    }
  fftw_execute(inv);
  fftw_destroy_plan(fwd);
  fftw_destroy_plan(inv);
  Image out(w, h, img.pixel_spacing);
  for (std::size_t i = 0; i < a.size(); ++i)
    out.pixels[i] = static_cast<float>(a[i].real() / (static_cast<double>(w) * h));
  return out;
}

}  // namespace

TEST(Filter, MatchesIndependent2dFiltering) {
  const Fixture f;
  const Image plain = f.spectrum.project(f.view);
  for (const char* spec :
       {"lowpass:0.1", "highpass:0.08", "bandpass:0.05,0.15", "highboost:2,0.1"}) {
    ProjectOptions opt;
    opt.filter = FrequencyFilter::parse(spec, 0.1);
    const Image filtered = f.spectrum.project(f.view, opt);
    const Image truth = filter_by_fft(
        plain, [&](double e1, double e2) { return opt.filter.response(std::hypot(e1, e2)); });
    // The lattice filters the very samples of the plain image; the Gauss rule's filtered and
    // plain images each lie within the rule's and transform's shares (2e-4) of their integrals
    const bool gauss = fvr::test_support::quadrature_under_test() == Quadrature::gauss;
    EXPECT_LE(cases::relative_error(filtered, truth), gauss ? 3e-4 : 1e-4) << spec;
    EXPECT_GT(cases::relative_error(plain, truth), 1e-2) << spec;  // the filter did something
  }
}

TEST(Filter, GaussianLowPassWidensTheBlobs) {
  // G_F in frequency is a Gaussian of variance s^2 = ln 2 / (2 pi^2 F^2) in space; convolving
  // the volume with it widens every blob's covariance by s^2 and keeps its integral.
  const Fixture f;
  const double cut = 0.08, s2 = std::numbers::ln2 / (2 * std::pow(std::numbers::pi * cut, 2));
  std::vector<GaussianBlob> wide = f.blobs;
  const auto det = [](const Mat3& m) { return dot(m.column(0), cross(m.column(1), m.column(2))); };
  for (auto& b : wide) {
    Mat3 c = b.covariance;
    for (int i = 0; i < 3; ++i) c.m[i][i] += s2;
    b.amplitude *= std::sqrt(det(b.covariance) / det(c));
    b.covariance = c;
  }
  ProjectOptions opt;
  opt.filter = FrequencyFilter::parse("lowpass:0.08", 0);
  EXPECT_LE(cases::relative_error(f.spectrum.project(f.view, opt), blob_projection(wide, f.view)),
            1e-4);
}

TEST(Filter, HighPassPlusLowPassIsTheImage) {
  const Fixture f;
  ProjectOptions lo, hi;
  lo.filter = FrequencyFilter::parse("lowpass:0.12", 0);
  hi.filter = FrequencyFilter::parse("highpass:0.12", 0);
  Image sum = f.spectrum.project(f.view, lo);
  const Image h = f.spectrum.project(f.view, hi);
  for (std::size_t i = 0; i < sum.pixels.size(); ++i) sum.pixels[i] += h.pixels[i];
  // The lattice samples all three on one grid; the quadrature's filtered rules reach further
  // (the filters' kernels widen the projection), so each is within its rule's share alone
  const bool gauss = fvr::test_support::quadrature_under_test() == Quadrature::gauss;
  EXPECT_LE(cases::relative_error(sum, f.spectrum.project(f.view)), gauss ? 2e-4 : 1e-6);
}

TEST(Filter, ProgressiveLevelIsTheImageLowPassedToItsCore) {
  // On a canvas much larger than the projection, so that the image-domain filter's own period
  // (the canvas) and the slice's are both far beyond the taper's kernel; compared inside the
  // fixture's view
  const Fixture f;
  View canvas = f.view;
  canvas.width = canvas.height = 400;
  const auto crop = [&](const Image& big) {
    Image small(f.view.width, f.view.height, f.view.pixel_spacing);
    const int dx = (canvas.width - f.view.width) / 2, dy = (canvas.height - f.view.height) / 2;
    for (int b = 0; b < small.height; ++b)
      for (int a = 0; a < small.width; ++a) small.at(a, b) = big.at(a + dx, b + dy);
    return small;
  };
  const Image full = f.spectrum.project(canvas);
  for (int level : {1, 2}) {
    ProjectOptions opt;
    opt.level = level;
    const Image coarse = crop(f.spectrum.project(canvas, opt));
    const double band = 1 / (2 * f.view.pixel_spacing * std::ldexp(1.0, level));
    const Image truth = crop(filter_by_fft(full, [&](double e1, double e2) {
      return level_taper(e1 / band) * level_taper(e2 / band);
    }));
    EXPECT_LE(cases::relative_error(coarse, truth), 1e-4) << "level " << level;
    EXPECT_GT(cases::relative_error(coarse, crop(full)), 5e-4) << "level " << level;
    RecordProperty("level" + std::to_string(level),
                   std::to_string(cases::relative_error(coarse, truth)));
  }
}

TEST(Filter, ParseRejectsMalformedSpecs) {
  for (const char* bad : {"lowpass", "lowpass:", "lowpass:-1", "lowpass:x", "highpass:0.1,0.2",
                          "bandpass:0.2,0.1", "bandpass:0.1", "highboost:-1", "notch:0.1"})
    EXPECT_THROW(FrequencyFilter::parse(bad, 0.1), UsageError) << bad;
  EXPECT_EQ(FrequencyFilter::parse("highboost:3", 0.2).f1, 0.2);
  EXPECT_NEAR(FrequencyFilter::parse("lowpass:0.1", 0).response(0.1), 0.5, 1e-15);
  EXPECT_EQ(level_taper(0.5), 1);
  EXPECT_EQ(level_taper(1.0), 0);
  EXPECT_NEAR(level_taper(0.8), 0.5, 1e-15);
}
