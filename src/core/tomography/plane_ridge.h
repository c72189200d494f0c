// A view's central plane as a ridge over one row of a frequency grid (internal): the plane
// blurred to D tri(D t), t the distance from it, D the thickness of the object along the view
// (the spectrum of an object D thick is smooth on the scale 1 / D). The reconstruction's density
// weights (plane_density) and the least-squares preconditioner both sum such ridges.
#pragma once

#include <algorithm>
#include <cmath>

namespace fvr::detail {

// row[i] += D max(0, 1 - D |slope i + offset|) for i in [0, n): the ridge of thickness D along
// a row whose frequencies lie at distance slope i + offset from the plane; only the strip
// |slope i + offset| < 1 / D is visited (its bounds clamped as doubles: a plane nearly along
// the row has huge ones).
inline void add_plane_ridge(double* row, long n, double slope, double offset, double D) {
  const double reach = 1 / D;
  double lo = 0, hi = static_cast<double>(n - 1);
  if (slope == 0) {
    if (std::abs(offset) >= reach) return;
  } else {
    const double a = (-reach - offset) / slope, b = (reach - offset) / slope;
    lo = std::max(lo, std::ceil(std::min(a, b)));
    hi = std::min(hi, std::floor(std::max(a, b)));
    if (lo > hi) return;
  }
  for (long i = static_cast<long>(lo); i <= static_cast<long>(hi); ++i)
    row[i] += D * std::max(0.0, 1 - D * std::abs(slope * static_cast<double>(i) + offset));
}

}  // namespace fvr::detail
