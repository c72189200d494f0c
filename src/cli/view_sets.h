// The views of a command: an orbit (about the up vector or a tilt axis, over an arc), random
// directions (cryo-EM style), or the list of a geometry file.
#pragma once

#include <cstdint>
#include <vector>

#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::cli {

// The request of an orbit about `axis`: up = the axis, normalised; the view direction the
// request's own made perpendicular to it (when they are parallel, the world axis x, y or z
// least aligned with the axis, made perpendicular). fvr::UsageError for a zero or non-finite
// axis.
ViewRequest tilt_request(ViewRequest request, Vec3 axis);

// `count` views turned from `base` about its up vector by arc * i / count degrees, i = 0 ..
// count - 1 (arc 360: the orbit of fvr::orbit_views).
std::vector<View> arc_views(const View& base, int count, double arc_degrees);

// The arc views of the request's view, all of one image size that holds the projected volume
// in each of them (unless the request gives the size).
std::vector<View> fitted_arc_views(const ViewRequest& request, const VolumeGeometry& volume,
                                   int count, double arc_degrees);

// `count` views with directions uniform on the sphere and up vectors uniform on the circle
// perpendicular to each (a fixed pseudo-random sequence of `seed`), every view centred and
// sized by `request` (its direction, up and angles ignored) against `volume`; without a
// requested size, every view gets the largest size that any of them needs.
std::vector<View> random_views(int count, std::uint64_t seed, const ViewRequest& request,
                               const VolumeGeometry& volume);

}  // namespace fvr::cli
