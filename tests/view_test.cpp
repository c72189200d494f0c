// View geometry: the defaults of docs/conventions.md, angles, default sizes, and refused requests.
#include <gtest/gtest.h>

#include <cmath>

#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/view.h"

using namespace fvr;

namespace {
const VolumeGeometry kGrid{{37, 64, 45}, {1, 1, 1}, {10, 20, 30}, Mat3{}};

void expect_vec(Vec3 a, Vec3 b, double tol = 1e-12) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}
}  // namespace

TEST(View, Defaults) {
  const View v = resolve_view({}, kGrid);
  expect_vec(v.direction, {0, 1, 0});
  expect_vec(v.up, {0, 0, 1});
  expect_vec(v.right, {1, 0, 0});
  expect_vec(v.center, {10 + 18, 20 + 31.5, 30 + 22});
  EXPECT_EQ(v.width, 37);
  EXPECT_EQ(v.height, 45);
  EXPECT_EQ(v.pixel_spacing, 1);
  // Pixel (0, 0) is the top left: -x, +z; pixel centres sit on voxel centres.
  expect_vec(v.pixel_center(0, 0), {10, 20 + 31.5, 30 + 44});
  expect_vec(v.pixel_center(36, 44), {10 + 36, 20 + 31.5, 30});
}

TEST(View, EvenSizeCentreBetweenPixels) {
  ViewRequest r;
  r.width = 4;
  r.height = 2;
  r.pixel_spacing = 0.5;
  const View v = resolve_view(r, kGrid);
  const Vec3 mid = 0.5 * (v.pixel_center(1, 0) + v.pixel_center(2, 1));
  expect_vec(mid, v.center);
}

TEST(View, AzimuthElevationRoll) {
  ViewRequest r;
  r.azimuth = 90;  // about +z: the view along +y turns to -x
  View v = resolve_view(r, kGrid);
  expect_vec(v.direction, {-1, 0, 0});
  expect_vec(v.up, {0, 0, 1});
  r = {};
  r.elevation = 30;  // camera raised: rays go downward
  v = resolve_view(r, kGrid);
  expect_vec(v.direction, {0, std::cos(M_PI / 6), -std::sin(M_PI / 6)});
  EXPECT_NEAR(dot(v.direction, v.up), 0, 1e-12);
  EXPECT_GT(v.up.y, 0);
  r = {};
  r.roll = 90;  // up turns about the view direction (+y): +z goes to +x... right-handed
  v = resolve_view(r, kGrid);
  expect_vec(v.up, {1, 0, 0});
  expect_vec(v.direction, {0, 1, 0});
}

TEST(View, UpIsMadeOrthogonal) {
  ViewRequest r;
  r.direction = {1, 1, 0};
  r.up = {0, 1, 1};
  const View v = resolve_view(r, kGrid);
  EXPECT_NEAR(dot(v.direction, v.up), 0, 1e-12);
  EXPECT_NEAR(norm(v.up), 1, 1e-12);
  expect_vec(v.right, cross(v.direction, v.up));
}

TEST(View, DefaultSizeHoldsTheProjectedVolume) {
  ViewRequest r;
  r.direction = {1, 0, 1};
  const View v = resolve_view(r, kGrid);
  // Box 37 x 64 x 45 seen along (1,0,1)/sqrt2 with up z made orthogonal: right is -y... the
  // image must span the projected extent along each image axis.
  EXPECT_GE(v.width * v.pixel_spacing, 2 * kGrid.projected_half_extent(v.right) - 1e-9);
  EXPECT_GE(v.height * v.pixel_spacing, 2 * kGrid.projected_half_extent(v.up) - 1e-9);
  EXPECT_LT(v.height * v.pixel_spacing, 2 * kGrid.projected_half_extent(v.up) + 1);
}

TEST(View, Refusals) {
  ViewRequest r;
  r.direction = {0, 0, 0};
  EXPECT_THROW(resolve_view(r, kGrid), UsageError);
  r = {};
  r.up = {0, 2, 0};
  EXPECT_THROW(resolve_view(r, kGrid), UsageError);
  r = {};
  r.up = {0, 0, 0};
  EXPECT_THROW(resolve_view(r, kGrid), UsageError);
  r = {};
  r.pixel_spacing = -1;
  EXPECT_THROW(resolve_view(r, kGrid), UsageError);
  r = {};
  r.direction = {NAN, 1, 0};
  EXPECT_THROW(resolve_view(r, kGrid), UsageError);
}

TEST(View, OrbitTurnsAboutUp) {
  const View v = orbit(resolve_view({}, kGrid), 90);
  expect_vec(v.direction, {-1, 0, 0});
  expect_vec(v.up, {0, 0, 1});
  expect_vec(v.right, cross(v.direction, v.up));
}

TEST(Phantom, SheppLoganDensitiesAtKnownPoints) {
  // n = 65: voxel 32 is the origin. Inside skull and brain only: 2 - 0.98 (Kak-Slaney) or
  // 1 - 0.8 (Toft). At (0, 0.35, -0.25) * n/2 the large ventricle-free ellipsoid adds 0.02 / 0.1.
  const int n = 65;
  const Volume a = make_phantom("shepp-logan", n), b = make_phantom("modified-shepp-logan", n);
  EXPECT_NEAR(a.at(32, 32, 32), 1.02, 1e-6);
  EXPECT_NEAR(b.at(32, 32, 32), 0.2, 1e-6);
  const int j = 32 + static_cast<int>(std::lround(0.35 * n / 2)),
            k = 32 - static_cast<int>(std::lround(0.25 * n / 2));
  EXPECT_NEAR(a.at(32, j, k), 1.04, 1e-6);
  EXPECT_NEAR(b.at(32, j, k), 0.3, 1e-6);
  EXPECT_EQ(a.at(0, 0, 0), 0.f);
  EXPECT_THROW(make_phantom("modified", n), UsageError);
}
