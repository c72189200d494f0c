// Band-limited blob test cases shared by the accuracy tests and the accuracy table.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fvr/image.h"
#include "fvr/phantom.h"
#include "fvr/view.h"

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
               {{70, 50, 36}, {0.8, 1.1, 1.6}, {10, -20, 5}, rotation({1, 2, 3}, 25)}, {}, {}};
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

}  // namespace fvr::cases
