// PoseProjection's pose gradient: against central differences of the projections at turned and
// shifted views over random grids, frames, views, pivots, filters and CTFs (white noise, whose
// spectrum reaches the Nyquist faces, so the slice's moving edges count); against the closed
// form of a Gaussian blob's projections; float against double; the refusals.
// FVR_POSE_SEED, FVR_POSE_CASES.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fvr/error.h"
#include "fvr/pose.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

namespace fvr {
namespace {

using test_support::env_or;
using test_support::Rng;

// exp([w]x), Rodrigues' formula.
Mat3 rotation(Vec3 w) {
  const double t = norm(w);
  Mat3 m;
  if (t == 0) return m;
  const Vec3 k = (1 / t) * w;
  const double K[3][3] = {{0, -k.z, k.y}, {k.z, 0, -k.x}, {-k.y, k.x, 0}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double kk = 0;
      for (int l = 0; l < 3; ++l) kk += K[i][l] * K[l][j];
      m.m[i][j] = (i == j ? 1.0 : 0.0) + std::sin(t) * K[i][j] + (1 - std::cos(t)) * kk;
    }
  return m;
}

// The view turned by exp([w]x) about the pivot, then its content moved by s (along its x axis
// and down its rows).
View posed(const View& v, Vec3 pivot, Vec3 w, double s1, double s2) {
  const Mat3 R = rotation(w);
  View out = v;
  out.direction = R * v.direction;
  out.up = R * v.up;
  out.right = R * v.right;
  out.center = pivot + R * (v.center - pivot) - s1 * out.right + s2 * out.up;
  return out;
}

double weighted(const std::vector<double>& stack, const std::vector<double>& w) {
  long double sum = 0;
  for (std::size_t i = 0; i < w.size(); ++i) sum += static_cast<long double>(stack[i]) * w[i];
  return static_cast<double>(sum);
}

std::array<double, 5> components(const PoseGradient& g) {
  return {g.rotation.x, g.rotation.y, g.rotation.z, g.shift[0], g.shift[1]};
}

TEST(Pose, GradientIsTheSlopeOfTurnedAndShiftedViews) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_POSE_SEED", 20261224));
  const long cases = env_or("FVR_POSE_CASES", 10);
  Rng r(seed);
  double worst = 0;
  for (long c = 0; c < cases; ++c) {
    const std::array<std::int64_t, 3> n{r.integer(5, 11), r.integer(5, 11), r.integer(5, 11)};
    const Volume vol = test_support::random_noise_volume(r, n);
    const View v = test_support::random_view(r, vol.geometry(), 14);
    const Vec3 pivot = vol.geometry().center() + r.uniform(0, 2) * r.direction();
    ProjectOptions o;
    if (r.chance(0.3)) {
      o.filter.kind = FrequencyFilter::Kind::lowpass;
      o.filter.f1 = r.uniform(0.2, 0.6) / v.pixel_spacing;
    }
    if (r.chance(0.3)) {
      o.ctf.enabled = true;
      o.ctf.defocus_u = r.uniform(20, 200);
      o.ctf.defocus_v = o.ctf.defocus_u * r.uniform(0.8, 1.2);
      o.ctf.defocus_angle = r.uniform(0, 180);
      o.ctf.spherical_aberration = 0.01;
    }
    SpectrumOptions so;
    so.precision = Precision::double_;
    so.tolerance = 2e-7;
    const Spectrum spectrum(vol, so);
    const PoseProjection p(spectrum, {v}, {pivot}, o);
    std::vector<double> w(p.stack().size());
    for (auto& x : w) x = r.uniform(-1, 1);
    const std::array<double, 5> g = components(p.gradient(w)[0]);
    // Central differences (h^2 ~ 1e-8 of the slope)
    const double h = 1e-4, hs = 1e-4 * v.pixel_spacing;
    std::array<double, 5> fd{};
    for (int k = 0; k < 5; ++k) {
      double L[2];
      for (int side = 0; side < 2; ++side) {
        const double t = side == 0 ? 1 : -1;
        Vec3 om{};
        double s[2] = {0, 0};
        if (k < 3)
          om[k] = t * h;
        else
          s[k - 3] = t * hs;
        const PoseProjection q(spectrum, {posed(v, pivot, om, s[0], s[1])}, {pivot}, o);
        L[side] = weighted(q.stack(), w);
      }
      fd[k] = (L[0] - L[1]) / (2 * (k < 3 ? h : hs));
    }
    double scale = 0, error = 0;
    for (int k = 0; k < 5; ++k) {
      // (a shift's slope per world unit against a turn's per radian: both per pixel moved)
      const double unit = k < 3 ? 1 : v.pixel_spacing * std::max(v.width, v.height);
      scale = std::max(scale, std::abs(fd[k]) / unit);
      error = std::max(error, std::abs(g[k] - fd[k]) / unit);
    }
    SCOPED_TRACE("case " + std::to_string(c) + " (seed " + std::to_string(seed) + ")");
    EXPECT_LE(error, 1e-5 * scale) << "rotation " << g[0] << " " << g[1] << " " << g[2]
                                   << " against " << fd[0] << " " << fd[1] << " " << fd[2];
    worst = std::max(worst, error / scale);
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

// The line integral of A exp(-|x - mu|^2 / (2 s^2)) along direction d through x.
long double blob_ray(Vec3 x, Vec3 d, Vec3 mu, double s) {
  const Vec3 r = x - mu;
  const long double along = dot(r, d);
  const long double dist2 = static_cast<long double>(dot(r, r)) - along * along;
  return std::sqrt(2 * 3.14159265358979323846L) * s * std::exp(-dist2 / (2.0L * s * s));
}

TEST(Pose, GradientOfABlobIsItsClosedFormsSlope) {
  Rng r(static_cast<unsigned long>(env_or("FVR_POSE_SEED", 20261224)) + 1);
  for (int c = 0; c < 3; ++c) {
    // (wide enough that its spectrum at the Nyquist faces, exp(-pi^2 s^2 / 2), is 2e-8, and
    // far enough from the box's faces, 6.5 s, that the sampled blob is whole)
    const std::int64_t N = 28;
    const double s = 1.9;
    const Vec3 mu{r.uniform(12.5, 15.5), r.uniform(12.5, 15.5), r.uniform(12.5, 15.5)};
    Volume vol({N, N, N}, {1, 1, 1}, {0, 0, 0}, Mat3{});
    for (std::int64_t z = 0; z < N; ++z)
      for (std::int64_t y = 0; y < N; ++y)
        for (std::int64_t x = 0; x < N; ++x) {
          const Vec3 d = Vec3{double(x), double(y), double(z)} - mu;
          vol.data[(z * N + y) * N + x] = static_cast<float>(std::exp(-dot(d, d) / (2 * s * s)));
        }
    const View v = test_support::whole_view(r, vol.geometry(), 1.0);
    const Vec3 pivot = vol.geometry().center() + r.uniform(0, 2) * r.direction();
    SpectrumOptions so;
    so.precision = Precision::double_;
    so.tolerance = 2e-7;
    const Spectrum spectrum(vol, so);
    const PoseProjection p(spectrum, {v}, {pivot});
    std::vector<double> w(p.stack().size());
    for (auto& x : w) x = r.uniform(-1, 1);
    const std::array<double, 5> g = components(p.gradient(w)[0]);
    // The closed form's central differences, in long double
    const auto loss = [&](const View& u) {
      long double sum = 0;
      for (int b = 0; b < u.height; ++b)
        for (int a = 0; a < u.width; ++a)
          sum += w[static_cast<std::size_t>(b) * u.width + a] *
                 blob_ray(u.pixel_center(a, b), u.direction, mu, s);
      return sum;
    };
    const double h = 1e-5;
    double scale = 0, error = 0;
    for (int k = 0; k < 5; ++k) {
      Vec3 om{};
      double sh[2] = {0, 0};
      if (k < 3)
        om[k] = h;
      else
        sh[k - 3] = h;
      const long double up = loss(posed(v, pivot, om, sh[0], sh[1]));
      const long double down = loss(posed(v, pivot, -om, -sh[0], -sh[1]));
      const double fd = static_cast<double>((up - down) / (2 * h));
      const double unit = k < 3 ? 1 : v.pixel_spacing * std::max(v.width, v.height);
      scale = std::max(scale, std::abs(fd) / unit);
      error = std::max(error, std::abs(g[k] - fd) / unit);
    }
    SCOPED_TRACE("case " + std::to_string(c));
    // (at the tolerance 2e-7, under 5e-7 measured; at 1e-6 up to 7e-6: the rule's error)
    EXPECT_LE(error, 1e-5 * scale);
    RecordProperty("relative_error_" + std::to_string(c), std::to_string(error / scale));
  }
}

TEST(Pose, FloatAgainstDouble) {
  Rng r(static_cast<unsigned long>(env_or("FVR_POSE_SEED", 20261224)) + 2);
  for (int c = 0; c < 4; ++c) {
    const std::array<std::int64_t, 3> n{r.integer(8, 16), r.integer(8, 16), r.integer(8, 16)};
    const Volume vol = test_support::random_noise_volume(r, n);
    const View v = test_support::random_view(r, vol.geometry(), 20);
    const Vec3 pivot = vol.geometry().center();
    SpectrumOptions single, dbl;
    single.precision = Precision::single;
    dbl.precision = Precision::double_;
    single.tolerance = dbl.tolerance = 1e-5;
    const PoseProjection a(Spectrum(vol, single), {v}, {pivot});
    const PoseProjection b(Spectrum(vol, dbl), {v}, {pivot});
    std::vector<double> w(a.stack().size());
    for (auto& x : w) x = r.uniform(-1, 1);
    const auto ga = components(a.gradient(w)[0]), gb = components(b.gradient(w)[0]);
    double scale = 0, error = 0;
    for (int k = 0; k < 5; ++k) {
      const double unit = k < 3 ? 1 : v.pixel_spacing * std::max(v.width, v.height);
      scale = std::max(scale, std::abs(gb[k]) / unit);
      error = std::max(error, std::abs(ga[k] - gb[k]) / unit);
    }
    EXPECT_LE(error, 1e-4 * scale) << "case " << c;
  }
}

TEST(Pose, Refusals) {
  Volume vol({8, 8, 8}, {1, 1, 1}, {0, 0, 0}, Mat3{});
  const Spectrum s(vol);
  const View v = resolve_view(ViewRequest{}, vol.geometry());
  EXPECT_THROW(PoseProjection(s, {v}, {}), UsageError);
  ProjectOptions level;
  level.level = 1;
  EXPECT_THROW(PoseProjection(s, {v}, {v.center}, level), UsageError);
  ProjectOptions energy;
  energy.energy_threshold = 0.1;
  EXPECT_THROW(PoseProjection(s, {v}, {v.center}, energy), UsageError);
  ProjectOptions lit;
  lit.lighting.depth_cue = 0.5;
  EXPECT_THROW(PoseProjection(s, {v}, {v.center}, lit), UsageError);
  ProjectOptions flipped;
  flipped.ctf.enabled = flipped.ctf.phase_flipped = true;
  flipped.ctf.defocus_u = flipped.ctf.defocus_v = 1e4;
  EXPECT_THROW(PoseProjection(s, {v}, {v.center}, flipped), UsageError);
  SpectrumOptions hartley;
  hartley.transform = Transform::hartley;
  hartley.quadrature = Quadrature::lattice;
  EXPECT_THROW(PoseProjection(Spectrum(vol, hartley), {v}, {v.center}), UsageError);
  SpectrumOptions lattice;
  lattice.quadrature = Quadrature::lattice;
  EXPECT_THROW(PoseProjection(Spectrum(vol, lattice), {v}, {v.center}), UsageError);
  const PoseProjection p(s, {v}, {v.center});
  EXPECT_THROW(p.gradient(std::vector<double>(3)), UsageError);
}

}  // namespace
}  // namespace fvr
