#include "view/quadrature/slice_region.h"

#include <algorithm>
#include <cmath>

#include "view/slice_geometry.h"

namespace fvr::detail {

namespace {

// The part of a convex polygon where a k1 + b k2 <= c (Sutherland-Hodgman, one edge).
std::vector<Point2> clip(const std::vector<Point2>& poly, double a, double b, double c) {
  std::vector<Point2> out;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 p = poly[i], q = poly[(i + 1) % n];
    const double fp = a * p.k1 + b * p.k2 - c, fq = a * q.k1 + b * q.k2 - c;
    if (fp <= 0) out.push_back(p);
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) {
      const double t = fp / (fp - fq);
      out.push_back({p.k1 + t * (q.k1 - p.k1), p.k2 + t * (q.k2 - p.k2)});
    }
  }
  return out;
}

}  // namespace

double SliceRegion::area() const {
  double a = 0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Point2 p = vertices[i], q = vertices[(i + 1) % vertices.size()];
    a += p.k1 * q.k2 - q.k1 * p.k2;
  }
  return 0.5 * a;
}

SliceRegion clip_region(const SliceRegion& region, double a, double b, double c) {
  SliceRegion r = region;
  r.vertices = clip(region.vertices, a, b, c);
  const double full = region.area();
  if (r.vertices.size() < 3 || !(r.area() > 1e-12 * full)) r.vertices.clear();
  return r;
}

SliceRegion slice_region(const VolumeGeometry& geom, const View& view, double band) {
  const double ps = view.pixel_spacing, h = band > 0 ? band : 0.5 / ps;
  const Vec3 e1 = view.right, e2 = -view.up;
  // The image's band, counter-clockwise, then each Nyquist face |kappa_a| <= 1/2 of the volume
  std::vector<Point2> poly{{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  const Vec3 u = index_frequency(geom, e1), v = index_frequency(geom, e2);
  for (int a = 0; a < 3; ++a) {
    if (std::abs(u[a]) + std::abs(v[a]) < 1e-14 * (norm(u) + norm(v))) continue;
    poly = clip(poly, u[a], v[a], 0.5);
    poly = clip(poly, -u[a], -v[a], 0.5);
  }
  poly = clip(poly, -1, 0, 0);  // k1 >= 0
  SliceRegion r;
  r.vertices = std::move(poly);
  if (!(r.area() > 1e-12 * h * h)) r.vertices.clear();

  // Bandwidths over the image's corner pixels and the voxel-centre box's corners
  for (int c = 0; c < 4; ++c) {
    const Vec3 x = view.pixel_center(c & 1 ? view.width - 1 : 0, c & 2 ? view.height - 1 : 0);
    for (int b = 0; b < 8; ++b) {
      const Vec3 p = geom.world({b & 1 ? geom.size[0] - 1.0 : 0.0, b & 2 ? geom.size[1] - 1.0 : 0.0,
                                 b & 4 ? geom.size[2] - 1.0 : 0.0});
      r.band1 = std::max(r.band1, std::abs(dot(x - p, e1)));
      r.band2 = std::max(r.band2, std::abs(dot(x - p, e2)));
    }
  }
  return r;
}

}  // namespace fvr::detail
