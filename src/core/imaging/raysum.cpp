#include "fvr/raysum.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fvr/error.h"
#include "fvr/threads.h"

namespace fvr {

namespace {

// Trilinear interpolation at a continuous index inside [0, n-1]^3.
inline float trilinear(const Volume& v, double x, double y, double z) {
  const std::int64_t nx = v.size[0], ny = v.size[1], nz = v.size[2];
  const std::int64_t i =
      std::clamp<std::int64_t>(static_cast<std::int64_t>(x), 0, std::max<std::int64_t>(nx - 2, 0));
  const std::int64_t j =
      std::clamp<std::int64_t>(static_cast<std::int64_t>(y), 0, std::max<std::int64_t>(ny - 2, 0));
  const std::int64_t k =
      std::clamp<std::int64_t>(static_cast<std::int64_t>(z), 0, std::max<std::int64_t>(nz - 2, 0));
  const double fx = x - i, fy = y - j, fz = z - k;
  const std::int64_t i1 = std::min(i + 1, nx - 1), j1 = std::min(j + 1, ny - 1),
                     k1 = std::min(k + 1, nz - 1);
  const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double c00 = lerp(v.at(i, j, k), v.at(i1, j, k), fx);
  const double c10 = lerp(v.at(i, j1, k), v.at(i1, j1, k), fx);
  const double c01 = lerp(v.at(i, j, k1), v.at(i1, j, k1), fx);
  const double c11 = lerp(v.at(i, j1, k1), v.at(i1, j1, k1), fx);
  return static_cast<float>(lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz));
}

}  // namespace

Image raysum(const Volume& vol, const View& view, int threads) {
  validate(vol);
  if (view.width <= 0 || view.height <= 0) throw UsageError("image size must be at least 1x1");
  Image img(view.width, view.height, view.pixel_spacing);

  // Ray direction in index space and the step that moves at most half a voxel per axis
  const Vec3 p0 = vol.index(view.pixel_center(0, 0));
  const Vec3 dcol = vol.index(view.pixel_center(1, 0)) - p0;
  const Vec3 drow = vol.index(view.pixel_center(0, 1)) - p0;
  const Vec3 dir = vol.index(view.center + view.direction) - vol.index(view.center);
  const double max_component = std::max({std::abs(dir.x), std::abs(dir.y), std::abs(dir.z)});
  const double h = 0.5 / max_component;  // world length per step
  const double hi[3] = {static_cast<double>(vol.size[0] - 1), static_cast<double>(vol.size[1] - 1),
                        static_cast<double>(vol.size[2] - 1)};

  parallel_for(view.height, threads, [&](std::int64_t b0, std::int64_t b1) {
    for (std::int64_t b = b0; b < b1; ++b)
      for (int a = 0; a < view.width; ++a) {
        // Clip the ray to the box of voxel centres
        const Vec3 p = p0 + static_cast<double>(a) * dcol + static_cast<double>(b) * drow;
        double t0 = -std::numeric_limits<double>::infinity(), t1 = -t0;
        bool miss = false;
        for (int ax = 0; ax < 3 && !miss; ++ax) {
          if (std::abs(dir[ax]) < 1e-15) {
            miss = p[ax] < 0 || p[ax] > hi[ax];
            continue;
          }
          double ta = (0 - p[ax]) / dir[ax], tb = (hi[ax] - p[ax]) / dir[ax];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (miss || !(t1 > t0)) continue;
        // Midpoint rule
        const std::int64_t steps = static_cast<std::int64_t>(std::ceil((t1 - t0) / h));
        const double dt = (t1 - t0) / static_cast<double>(steps);
        double sum = 0;
        for (std::int64_t s = 0; s < steps; ++s) {
          const double t = t0 + (s + 0.5) * dt;
          sum += trilinear(vol, p.x + t * dir.x, p.y + t * dir.y, p.z + t * dir.z);
        }
        img.at(a, static_cast<int>(b)) = static_cast<float>(sum * dt);
      }
  });
  return img;
}

}  // namespace fvr
