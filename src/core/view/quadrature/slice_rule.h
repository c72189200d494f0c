// A view's quadrature rule (docs/math.md, "The view as a quadrature"): iterated Gauss-Legendre
// over the slice region, with node counts derived from the tolerance and the integrand's
// bandwidths, so that the image is the integral at the pixels within the tolerance, whatever
// the volume holds. Internal.
#pragma once

#include <cstddef>
#include <vector>

#include "view/quadrature/slice_region.h"

namespace fvr::detail {

struct SliceRule {
  // Nodes (world frequency along e1 and e2, k1 >= 0) and their weights (frequency area)
  std::vector<double> k1, k2, weight;
  std::size_t size() const { return weight.size(); }
};

// The region in bands between its vertices' heights k2 (each band's edges are straight, so the
// integrand is smooth in it); in each band Gauss-Legendre rows in k2, along each row a
// Gauss-Legendre segment in k1. A row's count integrates every exponential of frequency up to
// band1 along it within eps of its length; a band's count does the same for frequency up to
// band2 plus the slopes of its edges times band1 (the row's ends move with k2). Together: the
// integral of any S(k) exp(2 pi i k . y) with |y . e_i| <= band_i, within about eps times the
// region's area times max |S|.
SliceRule slice_rule(const SliceRegion& region, double eps);
// The same nodes appended to `rule` (whose memory a caller keeps between views).
void append_slice_rule(const SliceRegion& region, double eps, SliceRule& rule);

// The number of nodes slice_rule would make, without making them.
std::size_t slice_rule_size(const SliceRegion& region, double eps);

// An upper bound of it from each band's longest row, without any Gauss-Legendre rule (for the
// memory check of a view before anything is computed: a huge image's rules are costly too).
double slice_rule_bound(const SliceRegion& region, double eps);

}  // namespace fvr::detail
