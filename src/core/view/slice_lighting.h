// What depth cueing and shading (ProjectOptions::lighting) do to a view's slice: per-view
// constants and the combination of a sample's value and derivative (docs/math.md, "Depth
// cueing and shading"). Internal.
#pragma once

#include <cmath>
#include <complex>

#include "fvr/error.h"
#include "fvr/lighting.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "view/slice_geometry.h"

namespace fvr::detail {

// With Phi the spectrum phase-centred on the centre voxel x_c and dPhi its derivative along the
// view direction d, a lit sample is
//   S = sigma(eta) (a0 Phi + i a1 dPhi) + b0 Phi,   sigma = A + i (g1 k1 + g2 k2),
// times the plain sample's phase and weights. dPhi = sum_a delta_a dPhi/dkappa_a over the grid
// axes (delta holds M_a dkappa_a/deta_d, so the tap weights' derivatives in grid units apply).
struct SliceLighting {
  bool active = false, cued = false, shaded = false;
  Vec3 delta;
  double a0 = 1, a1 = 0, b0 = 0;
  double ambient = 1, g1 = 0, g2 = 0;

  template <typename T>
  std::complex<T> combine(std::complex<T> phi, std::complex<T> dphi, double k1, double k2) const {
    std::complex<T> v(static_cast<T>(a0) * phi.real() - static_cast<T>(a1) * dphi.imag(),
                      static_cast<T>(a0) * phi.imag() + static_cast<T>(a1) * dphi.real());
    if (shaded) {
      const T g = static_cast<T>(g1 * k1 + g2 * k2);
      const T a = static_cast<T>(ambient);
      v = {a * v.real() - g * v.imag(), a * v.imag() + g * v.real()};
    }
    return v + static_cast<T>(b0) * phi;
  }
};

// Half the diagonal of the voxel-centre bounding box, D of docs/conventions.md.
inline double half_diagonal(const VolumeGeometry& geom) {
  const double x = geom.spacing.x * static_cast<double>(geom.size[0] - 1);
  const double y = geom.spacing.y * static_cast<double>(geom.size[1] - 1);
  const double z = geom.spacing.z * static_cast<double>(geom.size[2] - 1);
  return 0.5 * std::sqrt(x * x + y * y + z * z);
}

// Checks what a request's lighting asks for in itself.
inline void check_lighting(const Lighting& l) {
  if (!(l.depth_cue >= 0 && l.depth_cue <= 1))
    throw UsageError("depth cue must be between 0 and 1");
  if (!std::isfinite(l.light.x) || !std::isfinite(l.light.y) || !std::isfinite(l.light.z))
    throw UsageError("light direction must be finite");
  if (l.shaded() && !std::isnormal(norm(l.light)))
    throw UsageError("light direction must have a length between 1e-150 and 1e150");
  if (!(l.ambient >= 0 && l.ambient <= 1)) throw UsageError("ambient must be between 0 and 1");
}

// The constants of a view's slice (frequency steps d1, d2 along right and -up).
inline SliceLighting slice_lighting(const Lighting& l, const VolumeGeometry& geom,
                                    const std::array<long, 3>& centre,
                                    const std::array<long, 3>& padded, const View& view, double d1,
                                    double d2) {
  SliceLighting s;
  if (!l.active()) return s;
  s.active = true;
  const Vec3 d = view.direction;
  const double D = half_diagonal(geom);
  const double k = D > 0 ? l.depth_cue / D : 0;
  s.cued = k != 0;
  const Vec3 delta = index_frequency(geom, d);
  s.delta = {delta.x * padded[0], delta.y * padded[1], delta.z * padded[2]};
  s.a0 = 1 - k * dot(centre_world(geom, centre) - view.center, d);
  s.a1 = -k / kTwoPi;
  if (l.shaded()) {
    const Vec3 light = normalized(l.light);
    const double B = -(1 - l.ambient) * geom.min_spacing();
    s.shaded = true;
    s.ambient = l.ambient;
    s.b0 = k * B * dot(d, light);
    s.g1 = kTwoPi * B * d1 * dot(view.right, light);
    s.g2 = kTwoPi * B * d2 * dot(-view.up, light);
  }
  return s;
}

}  // namespace fvr::detail
