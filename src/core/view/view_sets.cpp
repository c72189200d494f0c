// View sets: turns of one view, and directions drawn uniformly on the sphere.
#include "fvr/view_sets.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "fvr/error.h"

namespace fvr {

namespace {

// A unit vector uniform on the sphere: a normal 3-vector, normalised (retried near zero).
Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  for (;;) {
    const Vec3 v{normal(rng), normal(rng), normal(rng)};
    if (norm(v) > 1e-3) return (1 / norm(v)) * v;
  }
}

}  // namespace

ViewRequest tilt_request(ViewRequest request, Vec3 axis) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(axis[a])) throw OptionError("tilt_axis", "must be finite");
  if (norm(axis) == 0) throw OptionError("tilt_axis", "the axis is the zero vector");
  const Vec3 up = normalized(axis);
  Vec3 d = request.direction;
  if (norm(d) == 0 || norm(cross(normalized(d), up)) < 1e-6) {
    // The world axis least aligned with the tilt axis.
    const Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    d = *std::min_element(std::begin(axes), std::end(axes), [&](Vec3 p, Vec3 q) {
      return std::abs(dot(p, up)) < std::abs(dot(q, up));
    });
  } else {
    d = normalized(d);
  }
  request.direction = normalized(d - dot(d, up) * up);
  request.up = up;
  return request;
}

std::vector<View> arc_views(const View& base, int count, double arc_degrees) {
  std::vector<View> views;
  for (int i = 0; i < std::max(1, count); ++i)
    views.push_back(orbit(base, arc_degrees * i / std::max(1, count)));
  return views;
}

std::vector<View> orbit_views(const View& base, int frames) {
  return arc_views(base, frames, 360.0);
}

std::vector<View> fitted_arc_views(const ViewRequest& request, const VolumeGeometry& volume,
                                   int count, double arc_degrees) {
  std::vector<View> views = arc_views(resolve_view(request, volume), count, arc_degrees);
  if (request.width > 0 && request.height > 0) return views;
  // One image size for all that holds the projected volume in every view (the first view's
  // size would crop the others of a volume that is not a cube about the axis)
  int width = 0, height = 0;
  for (const View& v : views) {
    ViewRequest r = request;
    r.azimuth = r.elevation = r.roll = 0;
    r.direction = v.direction;
    r.up = v.up;
    r.center = v.center;
    const View fitted = resolve_view(r, volume);
    width = std::max(width, fitted.width);
    height = std::max(height, fitted.height);
  }
  for (View& v : views) {
    if (request.width <= 0) v.width = width;
    if (request.height <= 0) v.height = height;
  }
  return views;
}

std::vector<View> random_views(int count, std::uint64_t seed, const ViewRequest& request,
                               const VolumeGeometry& volume) {
  // Step 1: directions on the sphere, up vectors on each one's circle.
  std::mt19937_64 rng(seed);
  std::vector<View> views;
  int width = 0, height = 0;
  for (int i = 0; i < count; ++i) {
    ViewRequest r = request;
    r.azimuth = r.elevation = r.roll = 0;
    r.direction = random_unit(rng);
    Vec3 up;
    do {
      const Vec3 u = random_unit(rng);
      up = u - dot(u, r.direction) * r.direction;
    } while (norm(up) < 1e-3);
    r.up = normalized(up);
    views.push_back(resolve_view(r, volume));
    width = std::max(width, views.back().width);
    height = std::max(height, views.back().height);
  }
  // Step 2: one image size for all (a stack has one).
  for (View& v : views) {
    v.width = request.width > 0 ? request.width : width;
    v.height = request.height > 0 ? request.height : height;
  }
  return views;
}

}  // namespace fvr
