#include "fvr/phantom.h"

#include <cmath>
#include <numbers>
#include <random>

#include "fvr/error.h"
#include "fvr/threads.h"

namespace fvr {

namespace {

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r.m[i][j] = 0;
      for (int k = 0; k < 3; ++k) r.m[i][j] += a.m[i][k] * b.m[k][j];
    }
  return r;
}

Mat3 rotation_zyx(double az, double ay, double ax) {
  const auto rz = [](double t) {
    Mat3 r;
    r.m = {{{std::cos(t), -std::sin(t), 0}, {std::sin(t), std::cos(t), 0}, {0, 0, 1}}};
    return r;
  };
  const auto ry = [](double t) {
    Mat3 r;
    r.m = {{{std::cos(t), 0, std::sin(t)}, {0, 1, 0}, {-std::sin(t), 0, std::cos(t)}}};
    return r;
  };
  const auto rx = [](double t) {
    Mat3 r;
    r.m = {{{1, 0, 0}, {0, std::cos(t), -std::sin(t)}, {0, std::sin(t), std::cos(t)}}};
    return r;
  };
  return multiply(rz(az), multiply(ry(ay), rx(ax)));
}

}  // namespace

Volume sample_blobs(const std::vector<GaussianBlob>& blobs, const VolumeGeometry& g) {
  Volume v(g.size, g.spacing, g.origin, g.direction);
  std::vector<Mat3> q;
  for (const auto& b : blobs) q.push_back(inverse(b.covariance));
  parallel_for(g.size[2], 0, [&](std::int64_t k0, std::int64_t k1) {
    for (std::int64_t k = k0; k < k1; ++k)
      for (std::int64_t j = 0; j < g.size[1]; ++j)
        for (std::int64_t i = 0; i < g.size[0]; ++i) {
          const Vec3 x =
              g.world({static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
          double sum = 0;
          for (std::size_t b = 0; b < blobs.size(); ++b) {
            const Vec3 r = x - blobs[b].mean;
            sum += blobs[b].amplitude * std::exp(-0.5 * dot(r, q[b] * r));
          }
          v.at(i, j, k) = static_cast<float>(sum);
        }
  });
  return v;
}

double blob_line_integral(const std::vector<GaussianBlob>& blobs, Vec3 p, Vec3 d) {
  double sum = 0;
  for (const auto& b : blobs) {
    const Mat3 q = inverse(b.covariance);
    const Vec3 r = p - b.mean, qr = q * r, qd = q * d;
    const double dqd = dot(d, qd), dqr = dot(d, qr);
    sum += b.amplitude * std::sqrt(2 * std::numbers::pi / dqd) *
           std::exp(-0.5 * (dot(r, qr) - dqr * dqr / dqd));
  }
  return sum;
}

Image blob_projection(const std::vector<GaussianBlob>& blobs, const View& view) {
  Image img(view.width, view.height, view.pixel_spacing);
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a)
      img.at(a, b) =
          static_cast<float>(blob_line_integral(blobs, view.pixel_center(a, b), view.direction));
  return img;
}

Image blob_lit_projection(const std::vector<GaussianBlob>& blobs, const View& view,
                          const Lighting& lighting, const VolumeGeometry& grid) {
  // Along x = p + s d, r = p - mu: f = I0-normalised Gaussian in s of mean s0 = -d'Qr / d'Qd and
  // variance 1 / d'Qd; the integrand is (1 - k t_p - k s)(alpha + beta s) f with t_p = (p - c).d,
  // alpha = A + (1 - A) h l'Qr, beta = (1 - A) h l'Qd (grad f = -Q (x - mu) f).
  const Vec3 d = view.direction;
  const double x = grid.spacing.x * static_cast<double>(grid.size[0] - 1);
  const double y = grid.spacing.y * static_cast<double>(grid.size[1] - 1);
  const double z = grid.spacing.z * static_cast<double>(grid.size[2] - 1);
  const double half_diagonal = 0.5 * std::sqrt(x * x + y * y + z * z);
  const double k = half_diagonal > 0 ? lighting.depth_cue / half_diagonal : 0;
  const bool shaded = lighting.shaded();
  const double A = shaded ? lighting.ambient : 1;
  const double hb = shaded ? (1 - A) * grid.min_spacing() : 0;
  const Vec3 l = shaded ? normalized(lighting.light) : Vec3{};
  Image img(view.width, view.height, view.pixel_spacing);
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a) {
      const Vec3 p = view.pixel_center(a, b);
      const double tp = dot(p - view.center, d);
      double sum = 0;
      for (const auto& blob : blobs) {
        const Mat3 q = inverse(blob.covariance);
        const Vec3 r = p - blob.mean, qr = q * r, qd = q * d;
        const double dqd = dot(d, qd), dqr = dot(d, qr);
        const double i0 = blob.amplitude * std::sqrt(2 * std::numbers::pi / dqd) *
                          std::exp(-0.5 * (dot(r, qr) - dqr * dqr / dqd));
        const double s0 = -dqr / dqd, s2 = s0 * s0 + 1 / dqd;
        const double alpha = A + hb * dot(l, qr), beta = hb * dot(l, qd), w0 = 1 - k * tp;
        sum += i0 * (w0 * alpha + (w0 * beta - k * alpha) * s0 - k * beta * s2);
      }
      img.at(a, b) = static_cast<float>(sum);
    }
  return img;
}

std::vector<GaussianBlob> random_blobs(const VolumeGeometry& g, int count, unsigned seed,
                                       bool anisotropic) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const double smax = std::max({g.spacing.x, g.spacing.y, g.spacing.z});
  double shortest = 1e300;
  for (int a = 0; a < 3; ++a)
    shortest = std::min(shortest, static_cast<double>(g.size[a] - 1) * g.spacing[a]);
  const double sigma_lo = 2.2 * smax, sigma_hi = std::max(sigma_lo, shortest / 12.5);
  std::vector<GaussianBlob> blobs;
  for (int b = 0; b < count; ++b) {
    // Shape: standard deviations and orientation
    GaussianBlob blob;
    blob.amplitude = 0.5 + u01(rng);
    double s[3];
    for (double& x : s) x = sigma_lo + (sigma_hi - sigma_lo) * u01(rng);
    if (!anisotropic) s[1] = s[2] = s[0];
    const Mat3 r =
        anisotropic ? rotation_zyx(6.3 * u01(rng), 6.3 * u01(rng), 6.3 * u01(rng)) : Mat3{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        blob.covariance.m[i][j] = 0;
        for (int k = 0; k < 3; ++k) blob.covariance.m[i][j] += r.m[i][k] * s[k] * s[k] * r.m[j][k];
      }
    // Centre: at least 6 standard deviations (along each axis) inside the box
    Vec3 idx;
    for (int a = 0; a < 3; ++a) {
      const Vec3 axis = g.direction.column(a);
      const double sd = std::sqrt(dot(axis, blob.covariance * axis)) / g.spacing[a];
      const double lo = 6 * sd, hi = static_cast<double>(g.size[a] - 1) - 6 * sd;
      if (hi < lo)
        throw Error("grid too small for band-limited blobs 6 standard deviations inside");
      idx[a] = lo + (hi - lo) * u01(rng);
    }
    blob.mean = g.world(idx);
    blobs.push_back(blob);
  }
  return blobs;
}

namespace {

// Kak & Slaney, Principles of Computerized Tomographic Imaging, table for the 3-D phantom:
// semi-axes a, b, c; centre x0, y0, z0; rotation about z (degrees); density.
struct Ellipsoid {
  double a, b, c, x0, y0, z0, phi, rho;
};
constexpr Ellipsoid kSheppLogan[] = {
    {0.6900, 0.920, 0.900, 0.000, 0.000, 0.000, 0, 2.00},
    {0.6624, 0.874, 0.880, 0.000, 0.000, 0.000, 0, -0.98},
    {0.4100, 0.160, 0.210, -0.220, 0.000, -0.250, 108, -0.02},
    {0.3100, 0.110, 0.220, 0.220, 0.000, -0.250, 72, -0.02},
    {0.2100, 0.250, 0.500, 0.000, 0.350, -0.250, 0, 0.02},
    {0.0460, 0.046, 0.046, 0.000, 0.100, -0.250, 0, 0.02},
    {0.0460, 0.023, 0.020, -0.080, -0.650, -0.250, 0, 0.01},
    {0.0460, 0.023, 0.020, 0.060, -0.650, -0.250, 90, 0.01},
    {0.0560, 0.040, 0.100, 0.060, -0.105, 0.625, 90, 0.02},
    {0.0560, 0.056, 0.100, 0.000, 0.100, 0.625, 0, -0.02},
};
// Toft's higher-contrast densities, the usual "modified" phantom
constexpr double kModifiedRho[] = {1, -0.8, -0.2, -0.2, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1};

// The tent-weighted share of ellipsoid `e` in the voxel centred on (x, y, z) of side `scale`:
// the tent (1 - |f|) per axis over +-1 voxel (the linear B-spline: partial volumes whose
// spectrum falls like sinc^2, so that the volume is close to band-limited), by kSub^3 points
// where the surface is near. Sampled at voxel centres alone the hard edges alias, and the
// band-limited projection of that staircase rings across the head; the plain partial volume
// (a box) still left faint rings.
constexpr int kSub = 8;
double tent_share(const Ellipsoid& e, double x, double y, double z, double scale, double reach,
                  const double (&tent)[kSub]) {
  const double t = e.phi * std::numbers::pi / 180, c = std::cos(t), s = std::sin(t);
  const auto inside = [&](double px, double py, double pz) {
    const double dx = px - e.x0, dy = py - e.y0, dz = pz - e.z0;
    const double xr = c * dx + s * dy, yr = -s * dx + c * dy;
    return std::pow(xr / e.a, 2) + std::pow(yr / e.b, 2) + std::pow(dz / e.c, 2);
  };
  // sqrt of the quadric changes by at most |grad| <= 1 / (shortest semi-axis) per unit length:
  // a voxel whose centre is further than its reach is wholly in or out
  const double shortest = std::min({e.a, e.b, e.c});
  const double r = std::sqrt(inside(x, y, z));
  if (std::abs(r - 1) > reach / shortest) return r <= 1 ? 1 : 0;
  double share = 0;
  for (int a = 0; a < kSub; ++a)
    for (int b = 0; b < kSub; ++b)
      for (int d = 0; d < kSub; ++d) {
        const double fa = 2 * (a + 0.5) / kSub - 1, fb = 2 * (b + 0.5) / kSub - 1,
                     fd = 2 * (d + 0.5) / kSub - 1;
        if (inside(x + fa * scale, y + fb * scale, z + fd * scale) <= 1)
          share += tent[a] * tent[b] * tent[d];
      }
  return share;
}

}  // namespace

Volume shepp_logan(int n, bool modified) {
  const double o = -(n - 1) / 2.0, scale = 2.0 / n;
  double tent[kSub], tent_sum = 0;
  for (int a = 0; a < kSub; ++a) tent_sum += tent[a] = 1 - std::abs(2 * (a + 0.5) / kSub - 1);
  for (double& w : tent) w /= tent_sum;
  // The tent's reach from the voxel centre (a voxel's diagonal), in the phantom's units
  const double reach = std::sqrt(3.0) * scale;
  Volume v({n, n, n}, {1, 1, 1}, {o, o, o});
  parallel_for(n, 0, [&](std::int64_t k0, std::int64_t k1) {
    for (std::int64_t k = k0; k < k1; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double x = (i + o) * scale, y = (j + o) * scale,
                       z = (static_cast<double>(k) + o) * scale;
          double sum = 0;
          for (int q = 0; q < 10; ++q)
            sum += tent_share(kSheppLogan[q], x, y, z, scale, reach, tent) *
                   (modified ? kModifiedRho[q] : kSheppLogan[q].rho);
          v.at(i, j, static_cast<std::int64_t>(k)) = static_cast<float>(sum);
        }
  });
  return v;
}

std::vector<GaussianBlob> blob_phantom_blobs(int n) {
  const double o = -(n - 1) / 2.0;
  VolumeGeometry g{{n, n, n}, {1, 1, 1}, {o, o, o}, Mat3{}};
  return random_blobs(g, 12, 1993, true);
}

Volume blob_phantom(int n) {
  const double o = -(n - 1) / 2.0;
  VolumeGeometry g{{n, n, n}, {1, 1, 1}, {o, o, o}, Mat3{}};
  return sample_blobs(blob_phantom_blobs(n), g);
}

Volume make_phantom(const std::string& name, int n) {
  if (n < 8)
    throw UsageError("phantom grid size must be at least 8 (got " + std::to_string(n) + ")");
  if (name == "shepp-logan") return shepp_logan(n);
  if (name == "modified-shepp-logan") return shepp_logan(n, true);
  if (name == "blobs") {
    if (n < 32)
      throw UsageError("the blobs phantom needs a grid of at least 32 (got " + std::to_string(n) +
                       ")");
    return blob_phantom(n);
  }
  throw UsageError("unknown phantom '" + name +
                   "' (choose shepp-logan, modified-shepp-logan or blobs)");
}

}  // namespace fvr
