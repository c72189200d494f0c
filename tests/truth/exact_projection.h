// The band-limited projection in closed form, the truth the quadrature tests judge by. The
// volume's spectrum is the voxels' DTFT inside the Nyquist box, so a view's projection is
//
//   P(x) = V sum_n v_n Psi((x - x_n) . e1, (x - x_n) . e2),  Psi(q) = int_Omega e^{2 pi i k.q} dk,
//
// Omega the slice's region (the plane inside the box and the image's band), and Psi, the
// transform of a polygon's indicator, is a sum over its edges (the divergence theorem). No
// quadrature and no period: exact but for double rounding, at a cost of voxels x pixels, so for
// small volumes. Written apart from the library's own region and rule.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <vector>

#include "fvr/image.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::truth {

using P2 = std::array<double, 2>;

// Keeps the part of a convex polygon where a x + b y <= c.
inline std::vector<P2> keep_below(const std::vector<P2>& poly, double a, double b, double c) {
  std::vector<P2> out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const P2 p = poly[i], q = poly[(i + 1) % poly.size()];
    const double fp = a * p[0] + b * p[1] - c, fq = a * q[0] + b * q[1] - c;
    if (fp <= 0) out.push_back(p);
    if (fp * fq < 0) {
      const double t = fp / (fp - fq);
      out.push_back({p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])});
    }
  }
  return out;
}

// The view's whole region Omega, counter-clockwise, in world frequency along right and -up.
inline std::vector<P2> view_region(const VolumeGeometry& g, const View& view) {
  const double h = 0.5 / view.pixel_spacing;
  std::vector<P2> poly{{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  const Vec3 e1 = view.right, e2 = -view.up;
  for (int a = 0; a < 3; ++a) {
    const Vec3 col = g.direction.column(a);
    const double u = g.spacing[a] * dot(col, e1), v = g.spacing[a] * dot(col, e2);
    if (std::abs(u) + std::abs(v) < 1e-14) continue;
    poly = keep_below(poly, u, v, 0.5);
    poly = keep_below(poly, -u, -v, 0.5);
  }
  return poly;
}

inline double polygon_radius(const std::vector<P2>& poly) {
  double r = 0;
  for (const P2& p : poly) r = std::max(r, std::hypot(p[0], p[1]));
  return r;
}

// int_poly exp(2 pi i k . q) dk for a counter-clockwise convex polygon.
inline std::complex<double> polygon_transform(const std::vector<P2>& poly, double q1, double q2,
                                              double radius) {
  const double Q1 = 2 * std::numbers::pi * q1, Q2 = 2 * std::numbers::pi * q2;
  const double QQ = Q1 * Q1 + Q2 * Q2;
  if (QQ * radius * radius < 1) {
    // Near q = 0 the edge sum cancels: Gauss-Legendre over the fan of triangles from vertex 0
    // (Duffy's map), exact to rounding for an integrand this smooth
    static const double x[10] = {-0.9739065285171717, -0.8650633666889845, -0.6794095682990244,
                                 -0.4333953941292472, -0.1488743389816312, 0.1488743389816312,
                                 0.4333953941292472,  0.6794095682990244,  0.8650633666889845,
                                 0.9739065285171717};
    static const double w[10] = {0.0666713443086881, 0.1494513491505806, 0.2190863625159820,
                                 0.2692667193099963, 0.2955242247147529, 0.2955242247147529,
                                 0.2692667193099963, 0.2190863625159820, 0.1494513491505806,
                                 0.0666713443086881};
    std::complex<double> sum = 0;
    for (std::size_t t = 1; t + 1 < poly.size(); ++t) {
      const P2 A = poly[0], B = poly[t], C = poly[t + 1];
      const double area2 = (B[0] - A[0]) * (C[1] - A[1]) - (C[0] - A[0]) * (B[1] - A[1]);
      for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j) {
          const double s = 0.5 * (1 + x[i]), r = (1 - s) * 0.5 * (1 + x[j]);
          const double k1 = A[0] + s * (B[0] - A[0]) + r * (C[0] - A[0]);
          const double k2 = A[1] + s * (B[1] - A[1]) + r * (C[1] - A[1]);
          sum += 0.25 * w[i] * w[j] * (1 - s) * area2 * std::polar(1.0, Q1 * k1 + Q2 * k2);
        }
    }
    return sum;
  }
  // Divergence theorem: int e^{iQ.k} = sum over edges (Q . n_e) int_e e^{iQ.k} ds / (i |Q|^2)
  std::complex<double> sum = 0;
  for (std::size_t e = 0; e < poly.size(); ++e) {
    const P2 A = poly[e], B = poly[(e + 1) % poly.size()];
    const double d1 = B[0] - A[0], d2 = B[1] - A[1];
    const double half = 0.5 * (Q1 * d1 + Q2 * d2);
    const double sinc = std::abs(half) < 1e-4 ? 1 - half * half / 6 : std::sin(half) / half;
    const double normal_dot = Q1 * d2 - Q2 * d1;  // Q . (outward normal x length)
    sum += normal_dot * sinc * std::polar(1.0, Q1 * 0.5 * (A[0] + B[0]) + Q2 * 0.5 * (A[1] + B[1]));
  }
  return sum / std::complex<double>(0, QQ);
}

// The exact band-limited projection of one view, in double: the region and the voxels'
// projected positions, made once; any pixel from them.
class ExactProjection {
 public:
  ExactProjection(const Volume& vol, const View& view) : view_(view) {
    const VolumeGeometry g = vol.geometry();
    omega_ = view_region(g, view);
    radius_ = polygon_radius(omega_);
    const Mat3& D = g.direction;
    voxel_ = std::abs(dot(D.column(0), cross(D.column(1), D.column(2)))) * g.spacing.x *
             g.spacing.y * g.spacing.z;
    for (long k = 0; k < vol.size[2]; ++k)
      for (long j = 0; j < vol.size[1]; ++j)
        for (long i = 0; i < vol.size[0]; ++i) {
          const double v = vol.data[(k * vol.size[1] + j) * vol.size[0] + i];
          if (v == 0) continue;
          const Vec3 x = g.world({double(i), double(j), double(k)});
          p1_.push_back(dot(x, view.right));
          p2_.push_back(dot(x, -view.up));
          value_.push_back(v);
        }
  }

  // Pixel (a, b), its sum over the voxels [n0, n1) (all of them by default).
  double at(int a, int b, std::size_t n0 = 0, std::size_t n1 = SIZE_MAX) const {
    const Vec3 x = view_.pixel_center(a, b);
    const double x1 = dot(x, view_.right), x2 = dot(x, -view_.up);
    double s = 0;
    for (std::size_t n = n0; n < std::min(n1, value_.size()); ++n)
      s += value_[n] * polygon_transform(omega_, x1 - p1_[n], x2 - p2_[n], radius_).real();
    return voxel_ * s;
  }

  // One pixel with the voxels split over all threads (a few pixels of a large volume).
  double at_parallel(int a, int b) const {
    constexpr int kChunks = 64;
    std::vector<double> part(kChunks, 0);
    parallel_for(kChunks, 0, [&](std::int64_t c0, std::int64_t c1) {
      for (std::int64_t c = c0; c < c1; ++c)
        part[c] = at(a, b, value_.size() * c / kChunks, value_.size() * (c + 1) / kChunks);
    });
    double s = 0;
    for (double p : part) s += p;
    return s;
  }

  // Every pixel, the pixels split over all threads.
  std::vector<double> image() const {
    std::vector<double> out(static_cast<std::size_t>(view_.width) * view_.height);
    parallel_for(static_cast<std::int64_t>(out.size()), 0, [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t px = b; px < e; ++px)
        out[px] = at(static_cast<int>(px % view_.width), static_cast<int>(px / view_.width));
    });
    return out;
  }

 private:
  View view_;
  std::vector<P2> omega_;
  double radius_ = 0, voxel_ = 0;
  std::vector<double> p1_, p2_, value_;
};

inline std::vector<double> exact_projection(const Volume& vol, const View& view) {
  return ExactProjection(vol, view).image();
}

// The accuracy contract the tests hold the Gauss quadrature to: each tolerance, the error it
// may reach (docs/conventions.md: 1e-5 may reach 2e-5, 1e-6 in double 2e-6), the precision it asks
// for.
struct ToleranceLevel {
  double tolerance, bound;
  Precision precision;
};
inline constexpr ToleranceLevel kToleranceLevels[] = {{1e-3, 1e-3, Precision::single},
                                                      {1e-4, 1e-4, Precision::single},
                                                      {1e-5, 2e-5, Precision::single},
                                                      {1e-6, 2e-6, Precision::double_}};

}  // namespace fvr::truth
