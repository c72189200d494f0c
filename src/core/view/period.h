// The period of a lattice view's slice, the size of its 2-D transform: what the image and the
// projection's span need at the settings' period factor (docs/math.md, "The lattice"). Shared by
// the Fourier and Hartley paths and the distributed spectrum. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "fvr/fftw.h"
#include "fvr/filter.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"

namespace fvr::detail {

// Transform size (pixels) of one image axis. The 2-D transform folds the projection with its
// period, and the band-limited projection has slowly decaying tails: the copies of the
// projection's support [lo, hi] shifted by the period must miss the image [-0.5, size - 0.5] by
// `margin` pixels, and the period is at least `factor_extent`. Returned as a double, before
// rounding to an FFT size, so that the caller can check what it costs before anything is
// allocated.
inline double period_needed(double lo, double hi, int size, double factor_extent, double margin) {
  return std::max(
      {static_cast<double>(size), factor_extent, size - 0.5 - lo + margin, hi + 0.5 + margin});
}

// Largest period (pixels) of a slice axis: beyond it no slice fits in any memory.
constexpr double kMaxPeriod = 1 << 28;

inline std::string format_count(double n) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", n);
  return b;
}

// The projection's support along image axis e, in pixels from pixel 0's centre: [lo, hi].
inline std::array<double, 2> projected_span(const VolumeGeometry& geom, const View& view, Vec3 e) {
  const double ps = view.pixel_spacing;
  const double c = dot(e, geom.center() - view.pixel_center(0, 0)) / ps;
  const double h = geom.projected_half_extent(e) / ps;
  return {c - h, c + h};
}

// Period (pixels, as a double) of a view's image axis e (size pixels) for a volume whose
// largest side is `side`, for a period factor f (units of the side): at least f times the side
// (f = 2 is the paper's twice-dense slice, section 5.2.1), the copies of the projection (f - 1)
// sides and at least 2 pixels away from the image.
inline double axis_period_needed(const VolumeGeometry& geom, const View& view, Vec3 e, int size,
                                 double factor, double side) {
  const double ps = view.pixel_spacing;
  const auto [lo, hi] = projected_span(geom, view, e);
  return period_needed(lo, hi, size, factor * side / ps, std::max(2.0, (factor - 1) * side / ps));
}

// Periods {L1, L2} of a view's slice along right and down, as doubles (see period_needed).
inline std::array<double, 2> slice_period_needed(const VolumeGeometry& geom, const View& view,
                                                 double factor) {
  const double side = largest_side(geom);
  return {axis_period_needed(geom, view, view.right, view.width, factor, side),
          axis_period_needed(geom, view, -view.up, view.height, factor, side)};
}

// The FFT sizes of those periods; throws fvr::Error when they are beyond any memory.
inline std::array<int, 2> slice_period(const std::array<double, 2>& need) {
  std::array<int, 2> L{};
  for (int i = 0; i < 2; ++i) {
    if (!(need[i] <= kMaxPeriod))
      throw MemoryError("the slice of this view would need a period of " + format_count(need[i]) +
                        " pixels; use a larger pixel spacing");
    L[i] = static_cast<int>(fft_size(static_cast<std::int64_t>(std::ceil(need[i] - 1e-9))));
  }
  return L;
}

}  // namespace fvr::detail
