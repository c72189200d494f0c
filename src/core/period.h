// The period of a view's slice, the size of its 2-D transform: what the image, the projection's
// span and the fold of the band-limited projection's tails need (docs/math.md, "The period"),
// and what a spectrum's largest samples near its Nyquist faces predict of that fold before
// anything is rendered. Shared by the Fourier and Hartley paths and the distributed spectrum.
// Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "fvr/filter.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "shell_peaks.h"
#include "spectrum_grid.h"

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

// Estimated fold error of a view's image (relative max), from the largest slice sample on the
// boundary of the integration region over the frequency cell (`boundary_f0`: the boundary's
// largest sample relative to the sample at 0, times the projection's integral f0 = F(0)), the
// image's peak, the volume's largest side, the period and the margin (world units between the
// image and the nearest copy of the projection's support):
// fold ~ C boundary f0 / (peak side^2) (side / period)^2 max(1, (side / margin)^2).
// C = 70 bounds what was measured against the independent reference on every shared volume
// (docs/accuracy.md) with a margin of at least the side (period factor 2 and more, where the
// last factor is 1). Below the side the tails of the nearest copy come closer: they fall like
// 1 / distance across a cut edge, and the square of it keeps the estimate above them.
// (In this product the sample at 0 cancels: lit slices whose sample at 0 vanishes keep it.)
inline double fold_estimate(double boundary_f0, double peak, double side, double period,
                            double margin) {
  if (!(peak > 0) || !(side > 0)) return 0;
  const double q = period / side;
  const double near = margin >= side ? 1 : (margin > 0 ? (side / margin) * (side / margin) : 1e300);
  return 70 * boundary_f0 / (peak * side * side) / (q * q) * near;
}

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

// Whether a view's pixels along image axis e (right, or down = -up) sit on voxel planes: e
// along a voxel axis, the pixel spacing that axis' spacing, pixel 0's centre on one of its
// planes. Along such an axis the band-limited projection of an unlit volume is the voxels'
// sinc interpolant in that coordinate, zero on every voxel plane outside the volume.
inline bool on_voxel_planes(const VolumeGeometry& geom, const View& view, Vec3 e) {
  for (int a = 0; a < 3; ++a) {
    const Vec3 d = geom.direction.column(a);
    if (!(std::abs(std::abs(dot(e, d)) - 1) <= 1e-12)) continue;
    const double s = geom.spacing[a];
    if (!(std::abs(view.pixel_spacing - s) <= 1e-9 * s)) return false;
    const double t = dot(view.pixel_center(0, 0) - geom.origin, d) / s;
    return std::abs(t - std::round(t)) <= 1e-6;
  }
  return false;
}

// Whether the period folds anything onto a view's pixels: not where both image axes sit on
// voxel planes (an unlit view along a voxel axis at the voxels' spacing, the radiographs of a
// CT volume's own axes), whose copies all fall on voxel positions outside the volume, where
// the projection is zero, so that the image is the voxel sums at any period that keeps the
// copies of the volume off it (docs/math.md, "The period").
inline bool period_folds(const VolumeGeometry& geom, const View& view, bool lit) {
  return lit || !on_voxel_planes(geom, view, view.right) || !on_voxel_planes(geom, view, -view.up);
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

// World distance between the image and the nearest copy of the projection's support at periods
// L (the margin of fold_estimate).
inline double period_margin(const VolumeGeometry& geom, const View& view,
                            const std::array<int, 2>& L) {
  double margin = kMaxPeriod;
  const Vec3 axes[2] = {view.right, -view.up};
  const int sizes[2] = {view.width, view.height};
  for (int i = 0; i < 2; ++i) {
    const auto [lo, hi] = projected_span(geom, view, axes[i]);
    margin = std::min({margin, L[i] + lo - (sizes[i] - 0.5), L[i] - 0.5 - hi});
  }
  return margin * view.pixel_spacing;
}

// The smallest spectrum magnitude the prediction assumes, relative to the largest: above the
// rounding noise of a transform in the precision (measured 2e-8 to 7e-8 in float), so that
// spectra equal but for rounding (the Fourier and Hartley paths', a distributed one's) choose
// the same period.
inline double boundary_floor(Precision precision) {
  return precision == Precision::single ? 3e-7 : 1e-14;
}

// Largest |response| of a filter over the image's band (its corners included).
inline double filter_gain(const FrequencyFilter& filter, double ps) {
  if (!filter.active()) return 1;
  double gain = 0;
  for (int i = 0; i <= 256; ++i)
    gain = std::max(gain, std::abs(filter.response(i / 256.0 * std::sqrt(0.5) / ps)));
  return gain;
}

// The period factor (units of the volume's largest side) a view starts at when the period is
// chosen for a fold target: the settings' `factor`, or less where the spectrum's peaks in the
// shells the slice's boundary can reach predict a fold within the target at a shorter margin.
// The prediction bounds the boundary's samples by the peaks there times the kernel's L1 norm
// cubed (and the filter's gain), at least boundary_floor, and the projection's integral over
// its peak by the area of its support; the image's own estimate (fold_estimate) then decides
// whether the margin was enough. Not for levels, energy thresholding or lighting, nor for an
// image that crops the projection (its peak is not the projection's) or a frame that is not
// orthonormal (the radii and steps below assume one).
inline double first_period_factor(const ShellPeaks& peaks, double kernel_l1_cubed, int width,
                                  const std::array<long, 3>& padded, Precision precision,
                                  const VolumeGeometry& geom, const View& view,
                                  const ProjectOptions& options, double factor, double target) {
  const bool plain =
      options.level == 0 && options.energy_threshold == 0 && !options.lighting.active();
  if (!(target > 0) || !plain || !(peaks.dc > 0) || factor <= 1) return factor;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (std::abs(dot(geom.direction.column(i), geom.direction.column(j)) - (i == j)) > 1e-9)
        return factor;
  const Vec3 axes[2] = {view.right, -view.up};
  const int sizes[2] = {view.width, view.height};
  for (int i = 0; i < 2; ++i) {
    const auto [lo, hi] = projected_span(geom, view, axes[i]);
    if (lo < -0.5 || hi > sizes[i] - 0.5) return factor;
  }
  const double side = largest_side(geom), ps = view.pixel_spacing;
  double s_min = geom.spacing[0], s_max = geom.spacing[0];
  long M_min = padded[0];
  for (int a = 1; a < 3; ++a) {
    s_min = std::min(s_min, geom.spacing[a]);
    s_max = std::max(s_max, geom.spacing[a]);
    M_min = std::min(M_min, padded[a]);
  }
  // The boundary: on a Nyquist face (|kappa| >= 1/2) or on the image's band |eta_i| = 1 / (2 ps)
  // (|kappa| >= s_min / (2 ps)); its samples lie within a step of it, their taps within
  // (w / 2 + 1) sqrt 3 / M of those.
  const int size_min = std::min(view.width, view.height);
  const double step = s_max / (size_min * ps);
  const double r =
      std::min(0.5, s_min / (2 * ps)) - step - (width / 2.0 + 1) * std::sqrt(3.0) / M_min;
  const double beyond = std::max(peaks.beyond(r), boundary_floor(precision) * peaks.beyond(0));
  const double boundary = beyond * kernel_l1_cubed * filter_gain(options.filter, ps) / peaks.dc;
  const double area =
      4 * geom.projected_half_extent(view.right) * geom.projected_half_extent(view.up);
  const double q = std::max(1.0, size_min * ps / side);  // the period is at least the image
  // 70 boundary area / side^2 / q^2 (side / margin)^2 <= target
  const double margin = side * std::sqrt(70 * boundary * area / (side * side) / target) / q;
  if (!(margin < (factor - 1) * side)) return factor;
  return 1 + std::max(margin, 2 * ps) / side;
}

}  // namespace fvr::detail
