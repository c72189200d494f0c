// View: the geometry of one parallel projection (see docs/conventions.md: view direction, up,
// right, image centre, pixel grid).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "fvr/geometry.h"
#include "fvr/volume.h"

namespace fvr {

// A fully specified view. Pixel (a, b), row 0 at the top, is centred at
//   center + (a - (width-1)/2) ps right - (b - (height-1)/2) ps up.
struct View {
  Vec3 direction{0, 1, 0};  // unit; the way rays travel
  Vec3 up{0, 0, 1};         // unit, orthogonal to direction
  Vec3 right{1, 0, 0};      // direction x up
  Vec3 center{0, 0, 0};
  int width = 0;
  int height = 0;
  double pixel_spacing = 1;

  Vec3 pixel_center(double col, double row) const;
};

// What a user asks for; unset fields take the defaults of docs/conventions.md.
struct ViewRequest {
  Vec3 direction{0, 1, 0};
  Vec3 up{0, 0, 1};
  // Degrees, applied to direction and up in this order: azimuth turns both about the up
  // vector (right-handed), elevation then tilts the camera up over the volume (positive looks
  // down onto it), roll then turns up about the view direction (right-handed).
  double azimuth = 0, elevation = 0, roll = 0;
  std::optional<Vec3> center;  // default: the volume's centre
  int width = 0, height = 0;   // 0: hold the whole projected volume
  double pixel_spacing = 0;    // 0: the smallest voxel spacing
};

// Resolves a request against a volume. Throws fvr::UsageError for a zero view vector, an up
// vector parallel to the view, a non-positive pixel spacing or negative sizes.
View resolve_view(const ViewRequest& request, const VolumeGeometry& volume);

// The view direction turned by `degrees` about the view's up vector (an orbit step).
View orbit(const View& view, double degrees);

}  // namespace fvr
