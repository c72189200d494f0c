// The spatial reference projector against the same analytic truth.
#include <gtest/gtest.h>

#include "blob_cases.h"
#include "fvr/raysum.h"

using namespace fvr;

TEST(Raysum, BlobsWithinThreePercent) {
  double worst = 0;
  for (const auto& c : cases::blob_cases()) {
    const Volume vol = sample_blobs(c.blobs, c.grid);
    for (const auto& req : c.views) {
      const View view = resolve_view(req, c.grid);
      worst =
          std::max(worst, cases::relative_error(raysum(vol, view), blob_projection(c.blobs, view)));
    }
  }
  EXPECT_LE(worst, 3e-2);
  EXPECT_GT(worst, 1e-4);  // trilinear interpolation is not exact: the bound means something
}

TEST(Raysum, AxisAlignedConstantVolume) {
  // The trilinear interpolant of a constant is constant over the box of voxel centres, so the
  // integral along y is (n_y - 1) * spacing.
  Volume v({8, 10, 6}, {1, 2, 1});
  std::fill(v.data.begin(), v.data.end(), 1.f);
  const VolumeGeometry& g = v.geometry();
  const Image img = raysum(v, resolve_view({}, g));
  for (float p : img.pixels) EXPECT_NEAR(p, 18.0, 1e-4);
}

TEST(Raysum, ThreadsGiveTheSameImage) {
  const Volume v = blob_phantom(32);
  const VolumeGeometry& g = v.geometry();
  ViewRequest r;
  r.direction = {1, 2, 3};
  const View view = resolve_view(r, g);
  const Image a = raysum(v, view, 1), b = raysum(v, view, 2);
  EXPECT_EQ(a.pixels, b.pixels);
}
