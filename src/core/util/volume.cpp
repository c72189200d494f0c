#include "fvr/volume.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fvr/error.h"

namespace fvr {

Volume::Volume(std::array<std::int64_t, 3> n, Vec3 spacing_, Vec3 origin_, Mat3 direction_)
    : VolumeGeometry{n, spacing_, origin_, direction_} {
  for (auto s : n)
    if (s <= 0) throw UsageError("volume size must be positive in every axis");
  data.assign(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0.f);
}

Vec3 VolumeGeometry::index(Vec3 p) const {
  const Vec3 q = inverse(direction) * (p - origin);
  return {q.x / spacing.x, q.y / spacing.y, q.z / spacing.z};
}

void validate(const Volume& v) {
  validate_geometry(v);
  if (v.data.size() != static_cast<std::size_t>(v.voxel_count()))
    throw Error("volume data length does not match its size");
}

void validate_geometry(const VolumeGeometry& v) {
  for (int a = 0; a < 3; ++a) {
    if (v.size[a] <= 0)
      throw Error("volume has an empty axis (size " + std::to_string(v.size[a]) + ")");
    if (!(v.spacing[a] > 0) || !std::isfinite(v.spacing[a])) {
      std::ostringstream s;
      s << "voxel spacing must be positive and finite; axis " << a << " has " << v.spacing[a];
      throw Error(s.str());
    }
  }
  const double det = determinant(v.direction);
  if (!std::isfinite(det) || std::abs(det) < 1e-6)
    throw Error("volume direction matrix is singular");
}

std::int64_t count_nonfinite(const Volume& v) {
  return std::count_if(v.data.begin(), v.data.end(), [](float x) { return !std::isfinite(x); });
}

std::int64_t count_nonfinite(const VolumeView& v) {
  const auto n = static_cast<std::size_t>(v.geometry.voxel_count());
  const auto bad = [](auto x) { return !std::isfinite(x); };
  return v.data ? std::count_if(v.data, v.data + n, bad)
                : std::count_if(v.data_double, v.data_double + n, bad);
}

std::int64_t replace_nonfinite(Volume& v, float value) {
  std::int64_t n = 0;
  for (float& x : v.data)
    if (!std::isfinite(x)) {
      x = value;
      ++n;
    }
  return n;
}

void hounsfield_to_attenuation(Volume& v, double mu_water) {
  for (float& x : v.data) x = static_cast<float>(std::max(0.0, mu_water * (1.0 + x / 1000.0)));
}

double border_median(const Volume& v) {
  std::vector<float> border;
  const auto [nx, ny, nz] = v.size;
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const bool edge = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
        if (edge)
          border.push_back(v.at(i, j, k));
        else if (i == 1 && nx > 2)
          i = nx - 2;  // skip the interior of the row
      }
  if (border.empty()) return 0;
  auto mid = border.begin() + static_cast<std::ptrdiff_t>(border.size() / 2);
  std::nth_element(border.begin(), mid, border.end());
  return *mid;
}

void subtract(Volume& v, double value) {
  for (float& x : v.data) x = static_cast<float>(x - value);
}

std::pair<float, float> value_range(const Volume& v) {
  if (v.data.empty()) return {0.f, 0.f};
  auto [lo, hi] = std::minmax_element(v.data.begin(), v.data.end());
  return {*lo, *hi};
}

}  // namespace fvr
