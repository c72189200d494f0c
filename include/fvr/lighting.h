// Depth cueing and directional shading computed on the slice (Totsuka and Levoy, "Frequency
// domain volume rendering", 1993): both keep the projection linear in the volume, so they cost
// one more gather per slice sample at most, never a second 3-D spectrum (docs/math.md).
#pragma once

#include <string>

#include "fvr/geometry.h"

namespace fvr {

// The integrand f of a projection becomes
//   w(t) (A f(x) - (1 - A) h l . grad f(x)),   w(t) = 1 - K t / D,
// with t = (x - c) . d the signed depth of x behind the plane through the image centre c
// perpendicular to the view direction d, D half the diagonal of the voxel-centre bounding box
// (docs/conventions.md), l the unit direction towards the light, A the ambient share and h the
// smallest voxel spacing (so h l . grad f is the change of f over one voxel towards the light).
struct Lighting {
  double depth_cue = 0;  // K in [0, 1]; 0: no depth cueing
  Vec3 light{};          // towards the light; zero: no shading
  double ambient = 1;    // A in [0, 1] (only with a light)

  bool cued() const { return depth_cue != 0; }
  bool shaded() const { return light.x != 0 || light.y != 0 || light.z != 0; }
  bool active() const { return cued() || shaded(); }
  std::string describe() const;

  // "--shade" text: LX,LY,LZ[,AMBIENT] (ambient 0.1 when left out). Throws fvr::UsageError.
  static Lighting parse_shade(const std::string& text);
};

}  // namespace fvr
