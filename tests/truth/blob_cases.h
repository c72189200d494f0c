// Band-limited blob test cases shared by the accuracy tests and the accuracy table.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "fvr/image.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::cases {

struct BlobCase {
  std::string name;
  VolumeGeometry grid;
  std::vector<GaussianBlob> blobs;
  std::vector<ViewRequest> views;
};

inline Mat3 rotation(Vec3 axis, double degrees) {
  Mat3 r;
  for (int c = 0; c < 3; ++c) {
    Vec3 e;
    e[c] = 1;
    const Vec3 v = fvr::rotate(e, axis, degrees);
    for (int i = 0; i < 3; ++i) r.m[i][c] = v[i];
  }
  return r;
}

inline std::vector<ViewRequest> oblique_views() {
  std::vector<ViewRequest> v(3);
  v[0].direction = {0.3, 1, 0.2};
  v[1].direction = {-0.7, 0.4, 0.6};
  v[1].up = {0.2, 0, 1};
  v[2].direction = {1, 1, 1};
  v[2].up = {0, 1, 0};
  return v;
}

// Max |image - truth| / max |truth|.
inline double relative_error(const Image& img, const Image& truth) {
  double err = 0, peak = 0;
  for (std::size_t i = 0; i < truth.pixels.size(); ++i) {
    err = std::max(err, std::abs(static_cast<double>(img.pixels[i]) - truth.pixels[i]));
    peak = std::max(peak, std::abs(static_cast<double>(truth.pixels[i])));
  }
  return err / peak;
}

inline std::vector<BlobCase> blob_cases() {
  std::vector<BlobCase> cs;
  {
    // Non-cubic, odd and even axes, unit spacing, anisotropic blobs, odd and even images.
    BlobCase c{"37x64x45 anisotropic blobs", {{37, 64, 45}, {1, 1, 1}, {-5, 3, 2}, Mat3{}}, {}, {}};
    c.blobs = random_blobs(c.grid, 6, 11, true);
    c.views = oblique_views();
    c.views[0].width = 61;
    c.views[0].height = 50;
    c.views[2].width = 64;
    c.views[2].height = 63;
    cs.push_back(c);
  }
  {
    // Anisotropic voxel spacing in a rotated frame; finer and coarser pixels.
    BlobCase c{"70x50x36 spacing 0.8,1.1,1.6 rotated",
               {{70, 50, 36}, {0.8, 1.1, 1.6}, {10, -20, 5}, rotation({1, 2, 3}, 25)},
               {},
               {}};
    c.blobs = random_blobs(c.grid, 5, 7, true);
    c.views = oblique_views();
    c.views[0].pixel_spacing = 0.6;
    c.views[1].pixel_spacing = 1.0;
    cs.push_back(c);
  }
  {
    // Even cube, a field of view smaller than the projection, off centre.
    BlobCase c{"48^3 cropped field of view", {{48, 48, 48}, {1, 1, 1}, {0, 0, 0}, Mat3{}}, {}, {}};
    c.blobs = random_blobs(c.grid, 8, 3, true);
    c.views = oblique_views();
    for (auto& v : c.views) {
      v.width = 21;
      v.height = 18;
      v.center = Vec3{20, 26, 22};
    }
    cs.push_back(c);
  }
  return cs;
}

// Worst relative error of a setting over every blob case and view.
inline double worst_blob_error(const std::vector<BlobCase>& cs, const SpectrumOptions& opt) {
  double worst = 0;
  for (const auto& c : cs) {
    const Spectrum sp(sample_blobs(c.blobs, c.grid), opt);
    for (const auto& req : c.views) {
      const View view = resolve_view(req, c.grid);
      worst = std::max(worst, relative_error(sp.project(view), blob_projection(c.blobs, view)));
    }
  }
  return worst;
}

// The view along index axis `axis` (world direction: column `axis` of the volume's direction),
// up along the next-but-one index axis, one pixel per voxel of the in-plane spacing `ps`.
inline View axis_view(const Volume& v, int axis, int sign = 1) {
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  ViewRequest req;
  req.direction = static_cast<double>(sign) * v.direction.column(axis);
  req.up = v.direction.column(a2);
  req.pixel_spacing = v.spacing[a1];
  req.width = static_cast<int>(v.size[a1]);
  req.height = static_cast<int>(v.size[a2]);
  return resolve_view(req, v.geometry());
}

// True when the view along `axis` has square pixels on the voxel grid.
inline bool axis_has_square_pixels(const Volume& v, int axis) {
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  return std::abs(v.spacing[a1] - v.spacing[a2]) <= 1e-6 * v.spacing[a1];
}

// The exact projection of an axis view: voxel sums along `axis` times the spacing.
inline Image voxel_sums(const Volume& v, const View& view, int axis) {
  Image truth(view.width, view.height, view.pixel_spacing);
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a) {
      const Vec3 idx = v.index(view.pixel_center(a, b));
      std::int64_t ijk[3] = {std::lround(idx.x), std::lround(idx.y), std::lround(idx.z)};
      double sum = 0;
      for (std::int64_t t = 0; t < v.size[axis]; ++t) {
        ijk[axis] = t;
        sum += v.at(ijk[0], ijk[1], ijk[2]);
      }
      truth.at(a, b) = static_cast<float>(sum * v.spacing[axis]);
    }
  return truth;
}

// A white-noise volume with non-zero borders (the hardest case for the kernel: energy up to
// the Nyquist faces and out to the edges) and its six axis views.
struct NoiseCase {
  Volume volume;
  std::vector<View> views;
  std::vector<Image> truth;
};

inline NoiseCase noise_case() {
  NoiseCase c;
  c.volume = Volume({19, 24, 13}, {1, 1, 1}, {-4, 7, 1.5});
  std::uint32_t state = 12345;
  for (float& x : c.volume.data) {
    state = state * 1664525u + 1013904223u;
    x = static_cast<float>(state >> 8) / static_cast<float>(1u << 24);
  }
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      c.views.push_back(axis_view(c.volume, axis, sign));
      c.truth.push_back(voxel_sums(c.volume, c.views.back(), axis));
    }
  return c;
}

}  // namespace fvr::cases
