// Raysum: the spatial-domain reference projector (line integrals of the trilinear interpolant).
#pragma once

#include "fvr/image.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

// For each pixel, integrates the trilinear interpolant of the voxels (zero outside the box of
// voxel centres) along the ray through the pixel centre, midpoint rule with a step of at most
// half a voxel in every index axis, multithreaded over rows. O(N^3) per view: the baseline for
// accuracy and speed comparisons.
Image raysum(const Volume& volume, const View& view, int threads = 0);

}  // namespace fvr
