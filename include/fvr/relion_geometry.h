// RELION's projection geometry (docs/cryo-em.md), as fvr views. RELION describes a particle
// image by ZYZ Euler angles rot, tilt, psi (degrees) and an origin shift (rlnOriginXAngst,
// rlnOriginYAngst, in world units):
//   - A = Euler matrix (rot about z, then tilt about the new y, then psi about the new z); in
//     the map's frame (its index axes x, y, z) the image's x axis (columns) is A's first row,
//     its y axis (rows, the file's first row first) the second, the rays the third;
//   - the map turns about its voxel floor(n/2) on every axis; an image's origin is its pixel
//     (floor(W/2), floor(H/2));
//   - the origin shift is what brings the particle to the image's origin: the map's centre
//     projects to pixel floor(W/2) - origin_x / ps, floor(H/2) - origin_y / ps.
// fvr's view of the same image: right = the image's x axis, up = minus its y axis (fvr's row 0
// is the top row, RELION's first row), the direction = the rays', and the centre where fvr's
// pixel grid puts RELION's.
#pragma once

#include "fvr/geometry.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

struct RelionPose {
  double rot = 0, tilt = 0, psi = 0;  // degrees
  double origin_x = 0, origin_y = 0;  // world units (Å for a map in Å)
};

// RELION's Euler matrix A(rot, tilt, psi) (degrees).
Mat3 relion_euler_matrix(double rot, double tilt, double psi);

// The view of a W x H image of pixel size `pixel_size` with this pose, of a map of geometry
// `map` (its index axes turned into the world by its direction matrix). fvr::UsageError for
// non-finite angles or shifts, a size below 1x1 or a pixel size that is not positive.
View relion_view(const VolumeGeometry& map, const RelionPose& pose, int width, int height,
                 double pixel_size);

// The pose of a view of the map: angles with tilt in [0, 180] and rot, psi in (-180, 180]
// (tilt 0 or 180: rot 0), the origin shift from the view's centre (its component along the
// rays, which no projection sees, dropped).
RelionPose relion_pose(const VolumeGeometry& map, const View& view);

}  // namespace fvr
