// The spectrum against a direct (slow) DFT: the interpolated, premultiplied, phase-centred
// half spectrum must equal the volume's DTFT at arbitrary frequencies.
#include <gtest/gtest.h>

#include <complex>
#include <numbers>
#include <random>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"

using namespace fvr;

namespace {

Volume random_volume(std::array<std::int64_t, 3> n, Vec3 spacing, Vec3 origin, Mat3 dir,
                     unsigned seed) {
  Volume v(n, spacing, origin, dir);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 2);
  for (float& x : v.data) x = u(rng);
  return v;
}

// V sum_n f_n exp(-2 pi i eta . x_n), and V sum |f_n| (the error scale).
std::pair<std::complex<double>, double> direct_transform(const Volume& v, Vec3 eta) {
  std::complex<double> sum = 0;
  double l1 = 0;
  const double vox = v.spacing.x * v.spacing.y * v.spacing.z;
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i) {
        const Vec3 x = v.world({double(i), double(j), double(k)});
        sum += double(v.at(i, j, k)) * std::polar(1.0, -2 * std::numbers::pi * dot(eta, x));
        l1 += std::abs(v.at(i, j, k));
      }
  return {vox * sum, vox * l1};
}

struct Case {
  KernelType kernel;
  int width;
  Precision precision;
  double bound;  // relative to V sum |f|
};

}  // namespace

TEST(Spectrum, MatchesDirectDft) {
  const Volume vol =
      random_volume({9, 12, 7}, {0.7, 1.0, 1.3}, {3, -2, 1}, cases::rotation({1, -1, 2}, 33), 42);
  const Case cs[] = {{KernelType::kaiser_bessel, 4, Precision::single, 5e-4},
                     {KernelType::kaiser_bessel, 7, Precision::double_, 1e-6},
                     {KernelType::kaiser_bessel, 10, Precision::double_, 1e-9},
                     {KernelType::trilinear, 2, Precision::double_, 3e-2}};
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const Mat3& D = vol.direction;
  for (const auto& c : cs) {
    SpectrumOptions opt;
    opt.kernel = c.kernel;
    opt.kernel_width = c.width;
    opt.precision = c.precision;
    opt.oversampling = 2.0;
    const Spectrum sp(vol, opt);
    double worst = 0;
    for (int i = 0; i < 200; ++i) {
      // A random index frequency in the Nyquist box, as a world frequency
      const Vec3 kappa{u(rng), u(rng), u(rng)};
      const Vec3 eta =
          D * Vec3{kappa.x / vol.spacing.x, kappa.y / vol.spacing.y, kappa.z / vol.spacing.z};
      const auto [truth, scale] = direct_transform(vol, eta);
      worst = std::max(worst, std::abs(sp.transform(eta) - truth) / scale);
    }
    EXPECT_LT(worst, c.bound) << to_string(c.kernel) << " w=" << c.width;
    // The bound is not loose: each case is within 1000x of it.
    EXPECT_GT(worst, c.bound * 1e-3) << to_string(c.kernel) << " w=" << c.width;
  }
}

// A spectrum whose 3-D transform was planned by measurement (FFTW_MEASURE overwrites its
// arrays while planning: the plan is made before the grid is filled) agrees with the direct
// DFT as the estimated one does; its wisdom exports and imports back; text that is not wisdom
// is refused.
TEST(Spectrum, MeasuredPlansAndWisdom) {
  const Volume vol =
      random_volume({9, 12, 7}, {0.7, 1.0, 1.3}, {3, -2, 1}, cases::rotation({1, -1, 2}, 33), 43);
  SpectrumOptions opt;
  opt.kernel = KernelType::kaiser_bessel;
  opt.kernel_width = 7;
  opt.precision = Precision::double_;
  opt.oversampling = 2.0;
  opt.measure_plans = true;
  const FftwPlanCounts before = fftw_plan_counts();
  const Spectrum sp(vol, opt);
  const FftwPlanCounts after = fftw_plan_counts();
  EXPECT_EQ(after.measured + after.from_wisdom, before.measured + before.from_wisdom + 1);
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double worst = 0;
  for (int i = 0; i < 100; ++i) {
    const Vec3 kappa{u(rng), u(rng), u(rng)};
    const Vec3 eta = vol.direction * Vec3{kappa.x / vol.spacing.x, kappa.y / vol.spacing.y,
                                          kappa.z / vol.spacing.z};
    const auto [truth, scale] = direct_transform(vol, eta);
    worst = std::max(worst, std::abs(sp.transform(eta) - truth) / scale);
  }
  EXPECT_LT(worst, 1e-6);
  const FftwWisdom w = export_fftw_wisdom();
  EXPECT_EQ(w.double_precision.rfind("(fftw-", 0), 0u) << w.double_precision.substr(0, 40);
  EXPECT_TRUE(import_fftw_wisdom(w));
  EXPECT_TRUE(import_fftw_wisdom({}));
  EXPECT_FALSE(import_fftw_wisdom({"(fftw-3 no wisdom here", ""}));
  // The same size again plans from the wisdom, without measuring
  const Spectrum again(vol, opt);
  EXPECT_EQ(fftw_plan_counts().from_wisdom, after.from_wisdom + 1);
}

TEST(Spectrum, ZeroOutsideNyquistBox) {
  const Volume vol = random_volume({8, 8, 8}, {1, 2, 1}, {}, Mat3{}, 1);
  const Spectrum sp(vol);
  EXPECT_EQ(sp.transform({0.51, 0, 0}), std::complex<double>(0));
  EXPECT_EQ(sp.transform({0, 0.26, 0}), std::complex<double>(0));
  EXPECT_NE(sp.transform({0, 0.24, 0}), std::complex<double>(0));
}

TEST(Spectrum, RefusesNonFiniteVoxels) {
  Volume vol = random_volume({8, 8, 8}, {1, 1, 1}, {}, Mat3{}, 1);
  vol.data[3] = std::numeric_limits<float>::quiet_NaN();
  vol.data[7] = std::numeric_limits<float>::infinity();
  try {
    Spectrum sp(vol);
    FAIL() << "accepted NaN voxels";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("2 NaN or infinite"), std::string::npos) << e.what();
  }
}

TEST(Spectrum, RefusesWhatDoesNotFitBeforeAllocating) {
  const Volume vol = random_volume({16, 16, 16}, {1, 1, 1}, {}, Mat3{}, 1);
  SpectrumOptions opt;
  opt.memory_limit = 1000;  // bytes
  try {
    Spectrum sp(vol, opt);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("KiB"), std::string::npos) << e.what();
  }
  EXPECT_GT(Spectrum::estimate_bytes({512, 512, 512}, choose_settings({})), 5e8);
}

TEST(Spectrum, PaddedSizesAreFftFriendly) {
  EXPECT_EQ(fft_size(37), 40);
  EXPECT_EQ(fft_size(74), 80);
  EXPECT_EQ(fft_size(97), 100);
  EXPECT_EQ(fft_size(128), 128);
  EXPECT_EQ(fft_size(1), 2);
  const Volume vol = random_volume({37, 20, 9}, {1, 1, 1}, {}, Mat3{}, 1);
  const Spectrum sp(vol);
  // Default padding 1.5: 55.5 -> 56 -> 60, 30 -> 30, 13.5 -> 14 -> 16.
  EXPECT_EQ(sp.padded_size(), (std::array<std::int64_t, 3>{60, 30, 16}));
}

TEST(Spectrum, ToleranceChoosesSettings) {
  SpectrumOptions opt;
  opt.tolerance = 1e-5;
  const Settings s = choose_settings(opt);
  EXPECT_EQ(s.kernel, KernelType::kaiser_bessel);
  EXPECT_GE(s.width, 6);
  opt.tolerance = 3e-7;
  EXPECT_EQ(choose_settings(opt).precision, Precision::double_);
  opt.tolerance = 1e-9;
  EXPECT_THROW(choose_settings(opt), UsageError);
  opt.tolerance = -1;
  EXPECT_THROW(choose_settings(opt), UsageError);
}

// A spectrum of voxels held elsewhere (fvr::VolumeView, what Python hands over without a copy):
// float voxels give the owning volume's spectrum to the bit, double voxels of the same values
// too (the premultiplication works in double either way), for both transforms and precisions;
// a view with no voxels, or both kinds, and NaN voxels are refused.
TEST(Spectrum, VolumeViewsReadTheVoxelsInPlace) {
  const Volume v =
      random_volume({13, 10, 17}, {1, 1.2, 0.8}, {1, 2, 3}, cases::rotation({1, 2, 0}, 25), 5);
  std::vector<double> wide(v.data.begin(), v.data.end());
  ViewRequest q;
  q.azimuth = 33;
  q.elevation = 12;
  const View view = resolve_view(q, v.geometry());
  for (Transform t : {Transform::fourier, Transform::hartley})
    for (Precision p : {Precision::single, Precision::double_}) {
      SpectrumOptions o;
      o.transform = t;
      o.precision = p;
      const Image owned = Spectrum(v, o).project(view);
      EXPECT_EQ(Spectrum(VolumeView(v), o).project(view).pixels, owned.pixels);
      EXPECT_EQ(Spectrum(VolumeView(v.geometry(), wide.data()), o).project(view).pixels,
                owned.pixels);
    }
  EXPECT_THROW(Spectrum{VolumeView{}}, Error);
  VolumeView both(v.geometry(), v.data.data());
  both.data_double = wide.data();
  EXPECT_THROW(Spectrum{both}, UsageError);
  wide[7] = NAN;
  try {
    Spectrum s(VolumeView(v.geometry(), wide.data()));
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1 NaN"), std::string::npos) << e.what();
  }
}

// A default Settings is what the default options resolve to.
TEST(Spectrum, DefaultSettingsAreTheDefaultOptionsChoice) {
  const Settings d, chosen = choose_settings({});
  EXPECT_EQ(d.kernel, chosen.kernel);
  EXPECT_EQ(d.width, chosen.width);
  EXPECT_EQ(d.oversampling, chosen.oversampling);
  EXPECT_EQ(d.precision, chosen.precision);
  EXPECT_EQ(d.quadrature, chosen.quadrature);
  EXPECT_EQ(d.period, chosen.period);
}
