// Volume: a 3-D scalar field sampled on a regular grid, with its place in the world.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fvr/geometry.h"

namespace fvr {

// Where the volume sits in the world, without its voxels.
struct VolumeGeometry {
  std::array<std::int64_t, 3> size{0, 0, 0};
  Vec3 spacing{1, 1, 1};
  Vec3 origin{0, 0, 0};
  Mat3 direction;  // column a is the world direction of index axis a

  std::int64_t voxel_count() const { return size[0] * size[1] * size[2]; }
  // World position of a (possibly fractional) voxel index.
  Vec3 world(Vec3 index) const;
  // Continuous index of a world position (inverse of world()).
  Vec3 index(Vec3 world_point) const;
  // Centre of the bounding box of the voxel centres.
  Vec3 center() const;
  double min_spacing() const;
  // Half of the volume's extent (size * spacing, the voxels' full box) projected on a unit axis.
  double projected_half_extent(Vec3 axis) const;
};

// Voxel index (i, j, k), i fastest, sits at origin + direction * diag(spacing) * (i, j, k).
// Values are float32; the continuous volume is their band-limited (sinc) interpolant.
struct Volume : VolumeGeometry {
  std::vector<float> data;

  Volume() = default;
  Volume(std::array<std::int64_t, 3> n, Vec3 spacing_, Vec3 origin_ = {}, Mat3 direction_ = {});

  const VolumeGeometry& geometry() const { return *this; }
  float& at(std::int64_t i, std::int64_t j, std::int64_t k) {
    return data[static_cast<std::size_t>((k * size[1] + j) * size[0] + i)];
  }
  float at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return data[static_cast<std::size_t>((k * size[1] + j) * size[0] + i)];
  }
};

// Voxels held elsewhere (a numpy array, a memory map), x fastest, in float or double (one of the
// two pointers set), with their geometry: what a Spectrum is built from without a copy of them.
// The caller keeps the voxels alive while the spectrum is built; it keeps none of them after.
struct VolumeView {
  VolumeGeometry geometry;
  const float* data = nullptr;
  const double* data_double = nullptr;

  VolumeView() = default;
  VolumeView(const VolumeGeometry& g, const float* voxels) : geometry(g), data(voxels) {}
  VolumeView(const VolumeGeometry& g, const double* voxels) : geometry(g), data_double(voxels) {}
  explicit VolumeView(const Volume& v) : geometry(v.geometry()), data(v.data.data()) {}
};

// Throws fvr::Error unless the geometry is usable: three positive sizes, positive finite
// spacing, an invertible direction matrix, data of the right length.
void validate(const Volume& v);
// The same for a geometry alone (no data).
void validate_geometry(const VolumeGeometry& v);

// Planes z_first .. z_first + z_count - 1 of a volume (x fastest), with the whole volume's
// geometry: what one process of a distributed render holds (fvr/mpi/distributed.h).
struct VolumeSlab {
  VolumeGeometry geometry;
  std::int64_t z_first = 0, z_count = 0;
  std::vector<float> data;
};

// Number of NaN or infinite voxels.
std::int64_t count_nonfinite(const Volume& v);
std::int64_t count_nonfinite(const VolumeView& v);
// Replaces NaN and infinite voxels by `value`; returns how many were replaced.
std::int64_t replace_nonfinite(Volume& v, float value);

// CT Hounsfield units to linear attenuation per world unit: mu = mu_water * (1 + HU/1000),
// clamped at 0.
void hounsfield_to_attenuation(Volume& v, double mu_water);

// Median of the voxels on the six faces of the grid.
double border_median(const Volume& v);
// Subtracts a constant from every voxel.
void subtract(Volume& v, double value);

// Minimum and maximum voxel value.
std::pair<float, float> value_range(const Volume& v);

}  // namespace fvr
