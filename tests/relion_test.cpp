// RELION's geometry, checked against its own definition, written
// here independently: the Euler matrix as the composition Rz(psi) Ry(tilt) Rz(rot), and the
// image as the line integrals through origin + shift + (i - floor(W/2)) ps x + (j - floor(H/2))
// ps y along the matrix's third row, x and y its first two (docs/cryo-em.md). RELION's own
// images are compared in tests/python/test_relion.py.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/relion_geometry.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

namespace {

using namespace fvr;
using fvr::test_support::Rng;
namespace ts = fvr::test_support;

// Passive rotations about z and y by `deg` degrees
Mat3 rz(double deg) {
  const double c = std::cos(deg * std::numbers::pi / 180),
               s = std::sin(deg * std::numbers::pi / 180);
  Mat3 m;
  m.m = {{{c, s, 0}, {-s, c, 0}, {0, 0, 1}}};
  return m;
}
Mat3 ry(double deg) {
  const double c = std::cos(deg * std::numbers::pi / 180),
               s = std::sin(deg * std::numbers::pi / 180);
  Mat3 m;
  m.m = {{{c, 0, -s}, {0, 1, 0}, {s, 0, c}}};
  return m;
}
Mat3 product(const Mat3& a, const Mat3& b) {
  Mat3 p;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      p.m[i][j] = 0;
      for (int k = 0; k < 3; ++k) p.m[i][j] += a.m[i][k] * b.m[k][j];
    }
  return p;
}
Vec3 row(const Mat3& a, int r) {
  return {a.m[r][0], a.m[r][1], a.m[r][2]};
}

RelionPose random_pose(Rng& r, double shift) {
  RelionPose p;
  p.rot = r.uniform(-180, 180);
  p.tilt = r.uniform(0, 180);
  p.psi = r.uniform(-180, 180);
  p.origin_x = r.uniform(-shift, shift);
  p.origin_y = r.uniform(-shift, shift);
  return p;
}

TEST(Relion, EulerMatrixIsTheComposition) {
  Rng r(1);
  for (int c = 0; c < 200; ++c) {
    const double rot = r.uniform(-360, 360), tilt = r.uniform(-360, 360),
                 psi = r.uniform(-360, 360);
    const Mat3 a = relion_euler_matrix(rot, tilt, psi);
    const Mat3 b = product(rz(psi), product(ry(tilt), rz(rot)));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) ASSERT_NEAR(a.m[i][j], b.m[i][j], 1e-14) << rot << " " << tilt;
  }
  // No rotation: the image's x and y are the map's, the rays along +z
  const View v = relion_view(VolumeGeometry{{8, 8, 8}, {1, 1, 1}, {0, 0, 0}, Mat3{}}, {}, 8, 8, 1);
  EXPECT_NEAR(v.right.x, 1, 1e-15);
  EXPECT_NEAR(v.up.y, -1, 1e-15);
  EXPECT_NEAR(v.direction.z, 1, 1e-15);
}

// Random maps (any size, spacing, origin, direction) and poses: the view's pixels are RELION's
// (the same points along the same rays), and the pose read back from the view gives the view
// back. FVR_RELION_SEED, FVR_RELION_CASES.
TEST(Relion, RandomPosesAreRelionsPixelsAndReadBack) {
  const unsigned long seed = static_cast<unsigned long>(ts::env_or("FVR_RELION_SEED", 2026));
  const long cases = ts::env_or("FVR_RELION_CASES", 300);
  Rng r(seed);
  for (long c = 0; c < cases; ++c) {
    VolumeGeometry map;
    for (int a = 0; a < 3; ++a) map.size[a] = r.integer(5, 40);
    const double s = r.uniform(0.5, 3);
    map.spacing = {s, s, s};
    map.origin = {r.uniform(-50, 50), r.uniform(-50, 50), r.uniform(-50, 50)};
    if (r.chance(0.5)) map.direction = ts::random_frame(r);
    const RelionPose pose = random_pose(r, 10);
    const int w = static_cast<int>(r.integer(1, 33)), h = static_cast<int>(r.integer(1, 33));
    const double ps = r.uniform(0.3, 4);
    const View v = relion_view(map, pose, w, h, ps);
    // RELION's definition, in the map's frame turned into the world
    const Mat3 a = relion_euler_matrix(pose.rot, pose.tilt, pose.psi);
    const Vec3 x = map.direction * row(a, 0), y = map.direction * row(a, 1),
               z = map.direction * row(a, 2);
    Vec3 centre_index;
    for (int k = 0; k < 3; ++k) centre_index[k] = static_cast<double>(map.size[k] / 2) * s;
    const Vec3 o = map.origin + map.direction * centre_index;
    for (int j : {0, h / 2, h - 1})
      for (int i : {0, w / 2, w - 1}) {
        const Vec3 relion =
            o + (pose.origin_x + (i - w / 2) * ps) * x + (pose.origin_y + (j - h / 2) * ps) * y;
        const Vec3 p = v.pixel_center(i, j);
        ASSERT_LT(norm(p - relion), 1e-9) << "seed " << seed << " case " << c;
      }
    ASSERT_LT(norm(v.direction - z), 1e-12);
    const RelionPose back = relion_pose(map, v);
    ASSERT_GE(back.tilt, 0);
    ASSERT_LE(back.tilt, 180);
    const View again = relion_view(map, back, w, h, ps);
    ASSERT_LT(norm(again.direction - v.direction), 1e-9) << "seed " << seed << " case " << c;
    ASSERT_LT(norm(again.up - v.up), 1e-9) << "seed " << seed << " case " << c;
    ASSERT_LT(norm(again.center - v.center), 1e-9 * (1 + norm(v.center)));
  }
}

// The projection of blobs at a RELION pose equals their line integrals through RELION's pixels.
TEST(Relion, ProjectionAtAPoseIsTheClosedFormThroughRelionsPixels) {
  const int n = 48;
  const VolumeGeometry map{{n, n, n}, {1.5, 1.5, 1.5}, {0, 0, 0}, Mat3{}};
  std::vector<GaussianBlob> blobs(3);
  const Vec3 means[3] = {{30, 40, 36}, {40, 30, 34}, {34, 36, 44}};
  for (int b = 0; b < 3; ++b) {
    blobs[b].mean = means[b];
    blobs[b].amplitude = 1 + 0.3 * b;
    for (int k = 0; k < 3; ++k) blobs[b].covariance.m[k][k] = 4.5 * 4.5;
  }
  SpectrumOptions o;
  o.tolerance = 1e-5;
  const Spectrum sp(sample_blobs(blobs, map), o);
  Rng r(5);
  for (int c = 0; c < 4; ++c) {
    const RelionPose pose = random_pose(r, 6);
    const int w = 40 + c, h = 44 - c;
    const double ps = 1.5;
    const Image img = sp.project(relion_view(map, pose, w, h, ps));
    const Mat3 a = relion_euler_matrix(pose.rot, pose.tilt, pose.psi);
    const Vec3 x = row(a, 0), y = row(a, 1), z = row(a, 2);
    const Vec3 o3{(n / 2) * 1.5, (n / 2) * 1.5, (n / 2) * 1.5};
    double peak = 0, worst = 0;
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const Vec3 p =
            o3 + (pose.origin_x + (i - w / 2) * ps) * x + (pose.origin_y + (j - h / 2) * ps) * y;
        const double truth = blob_line_integral(blobs, p, z);
        peak = std::max(peak, std::abs(truth));
        worst = std::max(worst, std::abs(img.at(i, j) - truth));
      }
    EXPECT_LT(worst / peak, 2e-5) << "case " << c;
  }
}

}  // namespace
