// The region a view integrates (docs/math.md, "The view as a quadrature"): the plane of the
// slice, inside the volume's Nyquist box and the image's band |eta . e_i| <= 1 / (2 ps), a
// convex polygon symmetric about the origin; kept as its half k1 >= 0 (the other half is its
// Hermitian mirror). Coordinates (k1, k2): world frequency along e1 = right and e2 = -up, cycles
// per world unit. With it, the bandwidths of the integrand along e1 and e2. Internal.
#pragma once

#include <vector>

#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::detail {

struct Point2 {
  double k1 = 0, k2 = 0;
};

struct SliceRegion {
  std::vector<Point2> vertices;  // counter-clockwise; empty when the region has no area
  // Largest |(x - p) . e_i| over the image's pixel centres x and the voxel centres p (at the
  // box's corners): the integrand S(k) exp(2 pi i k . x) holds no frequency beyond it along e_i.
  double band1 = 0, band2 = 0;
  double area() const;
};

// `band`: the half-width of the square of image frequencies kept (0: the image's band,
// 1 / (2 ps); progressive refinement keeps a smaller core).
SliceRegion slice_region(const VolumeGeometry& geom, const View& view, double band = 0);

// The part of a region where a k1 + b k2 <= c (its bandwidths kept).
SliceRegion clip_region(const SliceRegion& region, double a, double b, double c);

}  // namespace fvr::detail
