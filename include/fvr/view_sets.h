// Sets of views of one volume: an orbit or an arc about the up vector or a tilt axis (a
// tomographic tilt series), and random directions (cryo-EM style). What `fvr render --orbit`,
// `--arc`, `--tilt-axis` and `--random-views`, `fvr bench` and Python's fvr.orbit_views and
// fvr.random_views make.
#pragma once

#include <cstdint>
#include <vector>

#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

// The request of an orbit about `axis`: up = the axis, normalised; the view direction the
// request's own made perpendicular to it (when they are parallel, the world axis x, y or z
// least aligned with the axis, made perpendicular). fvr::UsageError for a zero or non-finite
// axis (fvr::OptionError "tilt_axis").
ViewRequest tilt_request(ViewRequest request, Vec3 axis);

// `count` views turned from `base` about its up vector by arc * i / count degrees, i = 0 ..
// count - 1 (arc 360: the orbit of fvr::orbit_views).
std::vector<View> arc_views(const View& base, int count, double arc_degrees);

// The views of an orbit: `frames` steps of 360°/frames about the base view's up vector, the
// base view first (turned by 0°). frames < 1: the base view itself.
std::vector<View> orbit_views(const View& base, int frames);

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

}  // namespace fvr
