// RELION's angles and shifts, to and from fvr views.
#include "fvr/relion_geometry.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fvr/error.h"

namespace fvr {

namespace {

constexpr double kDegree = std::numbers::pi / 180;

// The map's frame in the world: index axis a turned by the direction matrix
Vec3 to_world(const VolumeGeometry& map, Vec3 v) {
  return map.direction * v;
}
Vec3 to_map(const VolumeGeometry& map, Vec3 v) {
  return map.direction.transposed() * v;
}

// The world position of voxel floor(n/2) on every axis, RELION's centre of rotation
Vec3 rotation_centre(const VolumeGeometry& map) {
  Vec3 index;
  for (int a = 0; a < 3; ++a) index[a] = static_cast<double>(map.size[a] / 2) * map.spacing[a];
  return map.origin + to_world(map, index);
}

// Where fvr's pixel grid, centred between pixels for an even size, puts RELION's origin pixel
// floor(n/2): half a pixel before the centre when n is even
double grid_offset(int n, double pixel_size) {
  return ((n - 1) / 2.0 - static_cast<double>(n / 2)) * pixel_size;
}

Vec3 row(const Mat3& a, int r) {
  return {a.m[r][0], a.m[r][1], a.m[r][2]};
}

}  // namespace

Mat3 relion_euler_matrix(double rot, double tilt, double psi) {
  const double ca = std::cos(rot * kDegree), sa = std::sin(rot * kDegree);
  const double cb = std::cos(tilt * kDegree), sb = std::sin(tilt * kDegree);
  const double cg = std::cos(psi * kDegree), sg = std::sin(psi * kDegree);
  const double cc = cb * ca, cs = cb * sa, sc = sb * ca, ss = sb * sa;
  Mat3 a;
  a.m = {{{cg * cc - sg * sa, cg * cs + sg * ca, -cg * sb},
          {-sg * cc - cg * sa, -sg * cs + cg * ca, sg * sb},
          {sc, ss, cb}}};
  return a;
}

View relion_view(const VolumeGeometry& map, const RelionPose& pose, int width, int height,
                 double pixel_size) {
  for (double v : {pose.rot, pose.tilt, pose.psi, pose.origin_x, pose.origin_y})
    if (!std::isfinite(v)) throw UsageError("a RELION pose's angles and shifts must be finite");
  if (width < 1 || height < 1) throw UsageError("image size must be at least 1x1");
  if (!(pixel_size > 0) || !std::isfinite(pixel_size))
    throw UsageError("the pixel size must be positive and finite");
  const Mat3 a = relion_euler_matrix(pose.rot, pose.tilt, pose.psi);
  const Vec3 x = normalized(to_world(map, row(a, 0))), y = normalized(to_world(map, row(a, 1)));
  View v;
  v.direction = normalized(to_world(map, row(a, 2)));
  v.right = x;
  v.up = -y;
  v.width = width;
  v.height = height;
  v.pixel_spacing = pixel_size;
  v.center = rotation_centre(map) + (pose.origin_x + grid_offset(width, pixel_size)) * x +
             (pose.origin_y + grid_offset(height, pixel_size)) * y;
  return v;
}

RelionPose relion_pose(const VolumeGeometry& map, const View& view) {
  // A's rows in the map's frame: the image's x and y axes, the rays
  const Vec3 x = to_map(map, view.right), y = to_map(map, -view.up),
             z = to_map(map, view.direction);
  RelionPose p;
  const double c = std::clamp(z.z, -1.0, 1.0);
  p.tilt = std::acos(c) / kDegree;
  if (std::hypot(z.x, z.y) > 1e-9) {
    p.rot = std::atan2(z.y, z.x) / kDegree;
    p.psi = std::atan2(y.z, -x.z) / kDegree;
  } else if (c > 0) {  // tilt 0: only rot + psi is seen
    p.psi = std::atan2(x.y, x.x) / kDegree;
  } else {  // tilt 180: only psi - rot is seen
    p.psi = std::atan2(x.y, -x.x) / kDegree;
  }
  const Vec3 r = view.center - rotation_centre(map);
  p.origin_x = dot(r, view.right) - grid_offset(view.width, view.pixel_spacing);
  p.origin_y = dot(r, -view.up) - grid_offset(view.height, view.pixel_spacing);
  return p;
}

}  // namespace fvr
