#include "fvr/view.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "fvr/error.h"

namespace fvr {

Vec3 VolumeGeometry::world(Vec3 idx) const {
  return origin + direction * Vec3{idx.x * spacing.x, idx.y * spacing.y, idx.z * spacing.z};
}

Vec3 VolumeGeometry::center() const {
  return world({(size[0] - 1) / 2.0, (size[1] - 1) / 2.0, (size[2] - 1) / 2.0});
}

double VolumeGeometry::min_spacing() const {
  return std::min({spacing.x, spacing.y, spacing.z});
}

double VolumeGeometry::projected_half_extent(Vec3 axis) const {
  double h = 0;
  for (int a = 0; a < 3; ++a)
    h += 0.5 * static_cast<double>(size[a]) * spacing[a] * std::abs(dot(axis, direction.column(a)));
  return h;
}

Vec3 View::pixel_center(double col, double row) const {
  return center + ((col - (width - 1) / 2.0) * pixel_spacing) * right -
         ((row - (height - 1) / 2.0) * pixel_spacing) * up;
}

View resolve_view(const ViewRequest& req, const VolumeGeometry& vol) {
  // Validate the vectors
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(req.direction[a]) || !std::isfinite(req.up[a]))
      throw UsageError("view and up vectors must be finite");
  // Normalise without overflow or underflow: scale by the largest component first
  const auto unit = [](Vec3 v, const char* what) {
    const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (m == 0) throw UsageError(std::string("the ") + what + " is the zero vector");
    v = {v.x / m, v.y / m, v.z / m};
    return (1 / norm(v)) * v;
  };
  Vec3 d = unit(req.direction, "view direction"), up = unit(req.up, "up vector");
  if (norm(cross(d, up)) < 1e-6)
    throw UsageError("the up vector is parallel to the view direction");

  // Turn by azimuth, elevation, roll
  if (!std::isfinite(req.azimuth) || !std::isfinite(req.elevation) || !std::isfinite(req.roll))
    throw UsageError("angles must be finite numbers");
  up = normalized(up - dot(up, d) * d);
  d = rotate(d, up, req.azimuth);
  Vec3 right = cross(d, up);
  d = rotate(d, right, -req.elevation);
  up = rotate(up, right, -req.elevation);
  up = rotate(up, d, req.roll);
  up = normalized(up - dot(up, d) * d);
  d = normalized(d);

  View v;
  v.direction = d;
  v.up = up;
  v.right = cross(d, up);
  v.center = req.center ? *req.center : vol.center();

  // Pixel grid
  if (req.pixel_spacing < 0 || !std::isfinite(req.pixel_spacing))
    throw UsageError("pixel spacing must be positive");
  v.pixel_spacing = req.pixel_spacing > 0 ? req.pixel_spacing : vol.min_spacing();
  if (req.width < 0 || req.height < 0) throw UsageError("image size must be positive");
  const auto fit = [&](Vec3 axis) {
    const double n = 2 * vol.projected_half_extent(axis) / v.pixel_spacing;
    return std::max(1, static_cast<int>(std::ceil(n - 1e-6)));
  };
  v.width = req.width > 0 ? req.width : fit(v.right);
  v.height = req.height > 0 ? req.height : fit(v.up);
  return v;
}

View orbit(const View& view, double degrees) {
  View v = view;
  v.direction = normalized(rotate(view.direction, view.up, degrees));
  v.right = cross(v.direction, v.up);
  return v;
}

}  // namespace fvr
