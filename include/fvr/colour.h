// Colour (Malzbender 1993, section 6): an X-ray-like colour image is three projections, one per
// channel, of three emission-density volumes. A transfer function maps each voxel value to
// red, green and blue densities; each channel volume is then rendered like any scalar volume.
// Transfer function files (JSON) are read by fvr/io/transfer_function.h.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "fvr/volume.h"

namespace fvr {

// Piecewise linear map from a voxel value to (r, g, b) emission densities.
struct TransferFunction {
  // (value, r, g, b), values strictly increasing, densities >= 0.
  std::vector<std::array<double, 4>> points;

  // Linear between neighbouring points, clamped to the first and last point outside them;
  // (0, 0, 0) when there are no points, NaN densities for a NaN value.
  std::array<double, 3> operator()(double v) const;
};

// Names of the built-in colour maps, in the order colormap() lists them.
std::vector<std::string> colormap_names();

// A built-in colour map, its control points stretched over [lo, hi]: "gray", "hot", "bone",
// "cool", "viridis" (a few control points of each). Densities are the map's colours, 0..1.
// Throws fvr::UsageError for an unknown name (listing the names) or unless lo < hi, both
// finite.
TransferFunction colormap(const std::string& name, double lo, double hi);

// The three channel volumes (r, g, b densities per voxel, float32), each with v's geometry.
std::array<Volume, 3> apply_transfer_function(const Volume& v, const TransferFunction& tf);

}  // namespace fvr
