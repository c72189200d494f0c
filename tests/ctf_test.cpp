// The CTF in the forward model against an independent truth: the closed-form projection of
// Gaussian blobs has an analytic 2-D spectrum; the CTF (RELION's definitions, written out here
// again) multiplies it, and a fine Gauss-Legendre inverse transform over the image's band,
// itself converged beyond what it judges, gives every pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

namespace {

using namespace fvr;
using fvr::test_support::Rng;
constexpr double kPi = std::numbers::pi;

// RELION's CTF, from its definitions (ctf.h of RELION: -sin of K1 df u^2 + K2 u^4 - K5 - K3
// with RELION's signs: df = -(du + dv)/2 - (du - dv)/2 cos 2(theta - azimuth))
double relion_ctf(const Ctf& c, double x, double y) {
  const double v = c.voltage * 1e3;
  const double lambda = 12.2643247 / std::sqrt(v * (1 + v * 0.978466e-6));
  const double k1 = kPi * lambda, k2 = kPi / 2 * c.spherical_aberration * 1e7 * std::pow(lambda, 3);
  const double k3 =
      std::atan(c.amplitude_contrast / std::sqrt(1 - c.amplitude_contrast * c.amplitude_contrast));
  const double k4 = -c.bfactor / 4, k5 = c.phase_shift * kPi / 180;
  const double u2 = x * x + y * y;
  const double average = -(c.defocus_u + c.defocus_v) / 2,
               deviation = -(c.defocus_u - c.defocus_v) / 2;
  const double df =
      u2 == 0
          ? 0
          : average + deviation * std::cos(2 * (std::atan2(y, x) - c.defocus_angle * kPi / 180));
  return -std::sin(k1 * df * u2 + k2 * u2 * u2 - k5 - k3) * std::exp(k4 * u2);
}

std::vector<double> legendre_nodes(int n, std::vector<double>& weights) {
  std::vector<double> x(n);
  weights.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) {
        p0 = 1, p1 = z;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        weights[i] = 2 / ((1 - z * z) * std::pow(n * (z * p1 - p0) / (z * z - 1), 2));
        break;
      }
    }
    x[i] = z;
  }
  return x;
}

// The image of isotropic blobs (amplitude, mean, sigma) in `view` with the CTF, by n x n
// Gauss-Legendre nodes over the band |k_x|, |k_y| <= 1 / (2 ps).
Image truth(const std::vector<GaussianBlob>& blobs, const View& view, const Ctf& ctf, int n) {
  std::vector<double> w;
  const std::vector<double> t = legendre_nodes(n, w);
  const double band = 0.5 / view.pixel_spacing;
  // The spectrum times the CTF at the nodes, the blobs' centres as phases
  std::vector<std::complex<double>> f(static_cast<std::size_t>(n) * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double kx = band * t[i], ky = band * t[j];
      std::complex<double> sum = 0;
      for (const GaussianBlob& b : blobs) {
        const double s2 = b.covariance.m[0][0];
        const Vec3 r = b.mean - view.center;
        const double x = dot(r, view.right), y = -dot(r, view.up);
        sum += b.amplitude * std::sqrt(2 * kPi * s2) * 2 * kPi * s2 *
               std::exp(-2 * kPi * kPi * s2 * (kx * kx + ky * ky)) *
               std::polar(1.0, -2 * kPi * (kx * x + ky * y));
      }
      f[static_cast<std::size_t>(j) * n + i] =
          sum * relion_ctf(ctf, kx, ky) * w[i] * w[j] * band * band;
    }
  Image img(view.width, view.height, view.pixel_spacing);
  std::vector<std::complex<double>> row(static_cast<std::size_t>(n) * view.width);
  for (int j = 0; j < n; ++j)
    for (int a = 0; a < view.width; ++a) {
      const double x = (a - (view.width - 1) / 2.0) * view.pixel_spacing;
      std::complex<double> s = 0;
      for (int i = 0; i < n; ++i)
        s += f[static_cast<std::size_t>(j) * n + i] * std::polar(1.0, 2 * kPi * band * t[i] * x);
      row[static_cast<std::size_t>(j) * view.width + a] = s;
    }
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a) {
      const double y = (b - (view.height - 1) / 2.0) * view.pixel_spacing;
      std::complex<double> s = 0;
      for (int j = 0; j < n; ++j)
        s += row[static_cast<std::size_t>(j) * view.width + a] *
             std::polar(1.0, 2 * kPi * band * t[j] * y);
      img.at(a, b) = static_cast<float>(s.real());
    }
  return img;
}

// Phase flipping by its definition: the image's discrete Fourier transform on its own box,
// written out as sums, each coefficient times the sign of RELION's CTF at its frequency (+1 at
// 0), transformed back. The frequency of a coefficient is taken on the half kx >= 0 with the
// Nyquist row at +ky, a coefficient of the other half taking its mirror's sign (so that the
// image stays real: at the Nyquist frequencies an astigmatic CTF differs between +k and -k).
Image flipped_by_definition(const Image& img, const Ctf& ctf) {
  const int W = img.width, H = img.height;
  const double ps = img.pixel_spacing;
  const auto freq = [](int i, int n) { return (2 * i <= n ? i : i - n) / static_cast<double>(n); };
  std::vector<std::complex<double>> f(static_cast<std::size_t>(W) * H);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      std::complex<double> sum = 0;
      for (int b = 0; b < H; ++b)
        for (int a = 0; a < W; ++a)
          sum += static_cast<double>(img.at(a, b)) *
                 std::polar(
                     1.0,
                     -2 * kPi * (static_cast<double>(u) * a / W + static_cast<double>(v) * b / H));
      // The coefficient, or its mirror (-u, -v), on the half 2 u <= W, the Nyquist row +ky
      const bool kept = 2 * u < W || (2 * u == W && 2 * v <= H) || (u == 0 && 2 * v <= H);
      const int um = kept ? u : (W - u) % W, vm = kept ? v : (H - v) % H;
      const double sign = relion_ctf(ctf, freq(um, W) / ps, freq(vm, H) / ps) < 0 ? -1 : 1;
      f[static_cast<std::size_t>(v) * W + u] = sign * sum;
    }
  Image out(W, H, ps);
  for (int b = 0; b < H; ++b)
    for (int a = 0; a < W; ++a) {
      std::complex<double> sum = 0;
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u)
          sum +=
              f[static_cast<std::size_t>(v) * W + u] *
              std::polar(
                  1.0, 2 * kPi * (static_cast<double>(u) * a / W + static_cast<double>(v) * b / H));
      out.at(a, b) = static_cast<float>(sum.real() / (W * H));
    }
  return out;
}

double relative(const Image& a, const Image& b) {
  double d = 0, p = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    d = std::max(d, std::abs(double(a.pixels[i]) - b.pixels[i]));
    p = std::max(p, std::abs(double(b.pixels[i])));
  }
  return d / p;
}

TEST(Ctf, ValueIsRelionsDefinition) {
  Rng r(3);
  for (int c = 0; c < 200; ++c) {
    Ctf ctf;
    ctf.enabled = true;
    ctf.defocus_u = r.uniform(0, 40000);
    ctf.defocus_v = r.uniform(0, 40000);
    ctf.defocus_angle = r.uniform(-180, 180);
    ctf.voltage = r.uniform(80, 300);
    ctf.spherical_aberration = r.uniform(0, 3);
    ctf.amplitude_contrast = r.uniform(0, 0.3);
    ctf.phase_shift = r.uniform(-90, 90);
    ctf.bfactor = r.uniform(-50, 200);
    const double x = r.uniform(-0.6, 0.6), y = r.uniform(-0.6, 0.6);
    EXPECT_NEAR(ctf.value(x, y), relion_ctf(ctf, x, y), 1e-11 * (1 + std::abs(ctf.value(x, y))));
  }
  Ctf bad;
  bad.amplitude_contrast = 1;
  EXPECT_THROW(bad.check(), UsageError);
  bad.amplitude_contrast = 0.1;
  bad.voltage = 0;
  EXPECT_THROW(bad.check(), UsageError);
}

// Random views and CTFs: the image with the CTF within the tolerance of the truth.
// FVR_CTF_SEED, FVR_CTF_CASES.
TEST(Ctf, ProjectionWithACtfIsTheTruthToTheTolerance) {
  const unsigned long seed = static_cast<unsigned long>(test_support::env_or("FVR_CTF_SEED", 1993));
  const long cases = test_support::env_or("FVR_CTF_CASES", 4);
  const int n = 40;
  const VolumeGeometry grid{{n, n, n}, {1, 1, 1}, {0, 0, 0}, Mat3{}};
  Rng r(seed);
  std::vector<GaussianBlob> blobs(3);
  for (GaussianBlob& b : blobs) {
    const double s = r.uniform(2.6, 3.2);
    b.amplitude = r.uniform(0.5, 1.5);
    b.mean = {r.uniform(14, 26), r.uniform(14, 26), r.uniform(14, 26)};
    for (int k = 0; k < 3; ++k) b.covariance.m[k][k] = s * s;
  }
  SpectrumOptions o;
  o.tolerance = 1e-5;
  const Spectrum sp(sample_blobs(blobs, grid), o);
  for (long c = 0; c < cases; ++c) {
    ViewRequest q;
    q.direction = r.direction();
    q.width = static_cast<int>(r.integer(20, 36));
    q.height = static_cast<int>(r.integer(20, 36));
    q.pixel_spacing = 1;
    const View view = resolve_view(q, grid);
    ProjectOptions po;
    po.ctf.enabled = true;
    po.ctf.defocus_u = r.uniform(2000, 12000);
    po.ctf.defocus_v = po.ctf.defocus_u * r.uniform(0.8, 1.2);
    po.ctf.defocus_angle = r.uniform(-90, 90);
    po.ctf.voltage = r.chance(0.5) ? 300 : 200;
    po.ctf.phase_shift = r.chance(0.3) ? r.uniform(0, 90) : 0;
    po.ctf.bfactor = r.uniform(0, 40);
    const Image got = sp.project(view, po);
    const Image t = truth(blobs, view, po.ctf, 320), finer = truth(blobs, view, po.ctf, 400);
    ASSERT_LT(relative(t, finer), 1e-8) << "the truth has not converged; seed " << seed;
    EXPECT_LT(relative(got, finer), 2e-5) << "seed " << seed << " case " << c;
    // Phase-flipped: the truth flipped by the definition, a direct DFT on the box
    po.ctf.phase_flipped = true;
    const Image flipped = sp.project(view, po),
                flipped_truth = flipped_by_definition(finer, po.ctf);
    EXPECT_LT(relative(flipped, flipped_truth), 2e-5) << "seed " << seed << " case " << c;
    EXPECT_GT(relative(flipped, finer), 1e-2) << "flipping changed nothing; case " << c;
  }
}

TEST(Ctf, TheLatticeRefusesIt) {
  Volume v({16, 16, 16}, {1, 1, 1}, {0, 0, 0});
  SpectrumOptions o;
  o.quadrature = Quadrature::lattice;
  const Spectrum sp(v, o);
  ProjectOptions po;
  po.ctf.enabled = true;
  po.ctf.defocus_u = po.ctf.defocus_v = 10000;
  EXPECT_THROW(sp.project(resolve_view({}, v), po), UsageError);
}

}  // namespace
