// The geometry of one view's slice: its period (the 2-D transform size), the frequency steps
// along the image axes, the centring phases, the Nyquist faces it samples twice, the part of
// each row inside the Nyquist box. Shared by the Fourier (slice.cpp) and Hartley (hartley.cpp)
// paths. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"
#include "util/check.h"
#include "view/period.h"

namespace fvr::detail {

constexpr double kTwoPi = 2 * std::numbers::pi;

// The 2-D frequency grid of one view: frequencies k_i / (L_i ps) along the image axes
// e1 = right, e2 = -up (so that increasing k2 goes down the rows).
struct SliceGeometry {
  int L1 = 0, L2 = 0;  // transform size (the image's period, in pixels)
  Vec3 step1, step2;   // index-frequency (cycles per voxel) per unit k1, k2
  std::vector<std::complex<double>> phase1, phase2;  // centring phase per k1, per row
  double scale = 1;                                  // voxel volume x frequency cell
  std::array<bool, 3> halve_face{};                  // Nyquist faces sampled twice on this grid
  double d1 = 0, d2 = 0;                             // frequency step along each image axis
};

// Index frequency (cycles per voxel) of a world frequency: kappa = diag(spacing) D^T eta.
inline Vec3 index_frequency(const VolumeGeometry& geom, Vec3 eta) {
  const Vec3 t = geom.direction.transposed() * eta;
  return {t.x * geom.spacing.x, t.y * geom.spacing.y, t.z * geom.spacing.z};
}

// World volume of one voxel, |det D| s_x s_y s_z.
inline double voxel_volume(const VolumeGeometry& geom) {
  const Mat3& D = geom.direction;
  return std::abs(dot(D.column(0), cross(D.column(1), D.column(2)))) * geom.spacing.x *
         geom.spacing.y * geom.spacing.z;
}

// World position of the centre voxel c the spectra are phase-centred on.
inline Vec3 centre_world(const VolumeGeometry& geom, const std::array<long, 3>& centre) {
  return geom.world({static_cast<double>(centre[0]), static_cast<double>(centre[1]),
                     static_cast<double>(centre[2])});
}

inline SliceGeometry make_slice_geometry(const VolumeGeometry& geom,
                                         const std::array<long, 3>& centre, const View& view,
                                         const std::array<int, 2>& period) {
  SliceGeometry s;
  const double ps = view.pixel_spacing;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 origin_pixel = view.pixel_center(0, 0);
  s.L1 = period[0];
  s.L2 = period[1];
  const double d1 = 1.0 / (s.L1 * ps), d2 = 1.0 / (s.L2 * ps);

  // World frequency eta maps to index frequency kappa = diag(spacing) D^T eta
  s.step1 = index_frequency(geom, d1 * e1);
  s.step2 = index_frequency(geom, d2 * e2);
  s.d1 = d1;
  s.d2 = d2;

  // Phase that moves the transform's origin from the centre voxel to pixel (0, 0)
  const Vec3 r = origin_pixel - centre_world(geom, centre);
  s.phase1.resize(s.L1 / 2 + 1);
  for (int k = 0; k <= s.L1 / 2; ++k) s.phase1[k] = std::polar(1.0, kTwoPi * k * d1 * dot(e1, r));
  s.phase2.resize(s.L2);
  for (int j = 0; j < s.L2; ++j) {
    const int k = j < s.L2 / 2 ? j : j - s.L2;
    s.phase2[j] = std::polar(1.0, kTwoPi * k * d2 * dot(e2, r));
  }
  const Mat3& D = geom.direction;
  s.scale = voxel_volume(geom) * d1 * d2;

  // A Nyquist face of the volume whose opposite face is another bin of this grid: both
  // samples stand for the same frequency, so each is counted half.
  const Mat3 dual = inverse(D).transposed();
  for (int a = 0; a < 3; ++a) {
    const Vec3 eta = (1.0 / geom.spacing[a]) * dual.column(a);  // kappa_a += 1
    if (std::abs(dot(eta, view.direction)) > 1e-6 * norm(eta)) continue;
    const double p1 = dot(eta, e1) / d1, p2 = dot(eta, e2) / d2;
    const auto is_int = [](double p) { return std::abs(p - std::round(p)) < 1e-6; };
    if (!is_int(p1) || !is_int(p2)) continue;
    const long q1 = std::lround(p1), q2 = std::lround(p2);
    s.halve_face[a] = !(q1 % s.L1 == 0 && q2 % s.L2 == 0);
  }
  return s;
}

// Range of k1 in [0, kmax] for which base + k1 step stays inside the Nyquist box |kappa| <= 1/2
// (empty: first > second). The bounds are clamped to [0, kmax] before they become integers: a
// step component that is zero but for rounding (1e-17) puts them far beyond any integer.
inline std::pair<long, long> inside_box(Vec3 base, Vec3 step, long kmax) {
  double lo = 0, hi = static_cast<double>(kmax);
  const double lim = 0.5 + 1e-6;  // faces hit to the precision of the geometry
  for (int a = 0; a < 3; ++a) {
    if (step[a] == 0) {
      if (!(std::abs(base[a]) <= lim)) return {1, 0};
      continue;
    }
    double t0 = (-lim - base[a]) / step[a], t1 = (lim - base[a]) / step[a];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
  }
  if (!(lo <= hi)) return {1, 0};
  return {static_cast<long>(std::ceil(lo)), static_cast<long>(std::floor(hi))};
}

// The index frequencies of a run of samples along a row lie between its two ends (the row is a
// line and the box convex): checks both ends against the box. Once per run, never per sample.
inline void check_run_in_box(Vec3 first, Vec3 last) {
  for (int a = 0; a < 3; ++a)
    FVR_CHECK(std::abs(first[a]) <= 0.5 + 2e-6 && std::abs(last[a]) <= 0.5 + 2e-6,
              "slice sample outside the Nyquist box: axis " << a << ", kappa " << first[a] << " .. "
                                                            << last[a]);
}

// The factor of a sample at index frequency kappa on the Nyquist faces this grid samples
// twice: one half per such face it lies on.
inline double face_weight(const SliceGeometry& s, Vec3 kappa) {
  double f = 1;
  for (int a = 0; a < 3; ++a)
    if (s.halve_face[a] && std::abs(std::abs(kappa[a]) - 0.5) < 1e-6) f *= 0.5;
  return f;
}

}  // namespace fvr::detail
