// fvr backproject and fvr reconstruct through the binary, against closed forms and the
// projections fvr render writes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cli_support.h"
#include "fvr/image.h"
#include "fvr/io/stack.h"
#include "fvr/io/view_list.h"
#include "fvr/io/volume_io.h"
#include "fvr/phantom.h"
#include "fvr/volume.h"

namespace fs = std::filesystem;
using fvr::Image;
using fvr::Volume;

namespace {

using Result = fvr::testing::CommandResult;

constexpr std::size_t kGiB = std::size_t{1} << 30;

#define EXPECT_MESSAGE(result, text) \
  EXPECT_NE((result).output.find(text), std::string::npos) << (result).output

Volume random_volume(std::array<std::int64_t, 3> n, fvr::Vec3 spacing, unsigned seed) {
  Volume v(n, spacing, {-3.5, 1.25, 7});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (float& x : v.data) x = u(rng);
  return v;
}

std::vector<Image> random_stack(int views, int w, int h, double ps, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<Image> out(static_cast<std::size_t>(views), Image(w, h, ps));
  for (Image& img : out)
    for (float& p : img.pixels) p = u(rng);
  return out;
}

class TomographyCli : public fvr::testing::CliTest {};

// An axis-aligned view with pixel centres on voxel centres projects exact voxel sums times the
// spacing along the ray, so its adjoint spreads each pixel times that spacing along its ray:
// voxel (i, j, k) gets spacing_y * y(column i, row NZ - 1 - k) for every j.
TEST_F(TomographyCli, BackprojectOfAnAxisAlignedViewSpreadsEachPixelAlongItsRay) {
  const Volume grid = random_volume({9, 6, 7}, {1, 1.5, 1}, 1);
  fvr::io::write_volume(grid, path("like.nrrd"));
  char geometry[512];
  std::snprintf(geometry, sizeof geometry,
                R"({"pixel_spacing": 1, "size": [9, 7], "views": [{"view_dir": [0, 1, 0], )"
                R"("up": [0, 0, 1], "center": [%.17g, %.17g, %.17g]}]})",
                grid.center().x, grid.center().y, grid.center().z);
  std::ofstream(path("v.json")) << geometry;
  const auto y = random_stack(1, 9, 7, 1, 2);
  fvr::io::write_stack(y, path("y.nrrd"));
  const Result r = run("backproject -q " + path("y.nrrd") + " --geometry " + path("v.json") +
                       " --like " + path("like.nrrd") + " --tolerance 1e-6 -o " + path("bp.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  const Volume bp = fvr::io::read_volume(path("bp.nrrd"), kGiB);
  ASSERT_EQ(bp.size, grid.size);
  double err = 0, top = 0;
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 9; ++i) {
        const double truth = 1.5 * y[0].at(i, 6 - k);
        err = std::max(err, std::abs(bp.at(i, j, k) - truth));
        top = std::max(top, std::abs(truth));
      }
  std::printf("axis-aligned back-projection: relative error %.3g\n", err / top);
  EXPECT_LT(err / top, 1e-5);
}

// <A x, y> = <x, A^T y> with A x the stack fvr render writes and A^T y what fvr backproject
// writes, over random views of an odd, anisotropic grid. The volume is band-limited (blobs) and
// the 17 x 15 images crop its projections, so render keeps every view at the base period, the
// projector's (a view that holds a band-limited projection whole may start below it: docs/math.md,
// "The period").
TEST_F(TomographyCli, BackprojectIsTheAdjointOfRenderThroughFiles) {
  const fvr::VolumeGeometry grid{{45, 39, 47}, {1, 1.25, 0.8}, {-3.5, 1.25, 7}, {}};
  const Volume x = fvr::sample_blobs(fvr::random_blobs(grid, 3, 5, false), grid);
  fvr::io::write_volume(x, path("x.nrrd"));
  for (const char* precision : {"float", "double"}) {
    const std::string p = precision;
    const Result ax =
        run("render -q " + path("x.nrrd") + " --random-views 4 --seed 9 --size 17x15 " +
            "--precision " + p + " --stack " + path("ax_" + p + ".nrrd") + " --geometry " +
            path("v_" + p + ".json"));
    ASSERT_EQ(ax.status, 0) << ax.output;
    const auto y = random_stack(4, 17, 15, 0.8, 4);
    fvr::io::write_stack(y, path("y_" + p + ".nrrd"));
    const Result aty = run("backproject -q " + path("y_" + p + ".nrrd") + " --geometry " +
                           path("v_" + p + ".json") + " --like " + path("x.nrrd") +
                           " --precision " + p + " -o " + path("aty_" + p + ".nrrd"));
    ASSERT_EQ(aty.status, 0) << aty.output;
    const auto axs = fvr::io::read_stack(path("ax_" + p + ".nrrd"), kGiB);
    const Volume atys = fvr::io::read_volume(path("aty_" + p + ".nrrd"), kGiB);
    double lhs = 0, rhs = 0, lhs_abs = 0;
    for (std::size_t v = 0; v < y.size(); ++v)
      for (std::size_t i = 0; i < y[v].pixels.size(); ++i) {
        lhs += double(axs[v].pixels[i]) * y[v].pixels[i];
        lhs_abs += std::abs(double(axs[v].pixels[i]) * y[v].pixels[i]);
      }
    for (std::size_t i = 0; i < x.data.size(); ++i) rhs += double(x.data[i]) * atys.data[i];
    std::printf("%s: <Ax,y> %.9g, <x,A^T y> %.9g, relative %.3g\n", precision, lhs, rhs,
                std::abs(lhs - rhs) / lhs_abs);
    EXPECT_LT(std::abs(lhs - rhs) / lhs_abs, 1e-6) << precision;
  }
}

// The same through files for a noise volume (energy up to the Nyquist faces, where the lattice's
// period grows with the data and its stacks are no linear map) under the Gauss quadrature, with
// its default tolerance: one linear map and its adjoint, to the float files' rounding.
TEST_F(TomographyCli, GaussBackprojectIsTheAdjointOfRenderOfNoise) {
  const Volume x = random_volume({21, 18, 23}, {1, 1.25, 0.8}, 5);
  fvr::io::write_volume(x, path("noise.nrrd"));
  const Result ax = run("render -q " + path("noise.nrrd") +
                        " --quadrature gauss --random-views 3 --seed 4 --size 19x23 --stack " +
                        path("ax.nrrd") + " --geometry " + path("v.json"));
  ASSERT_EQ(ax.status, 0) << ax.output;
  const auto y = random_stack(3, 19, 23, 0.8, 6);
  fvr::io::write_stack(y, path("y.nrrd"));
  const Result aty =
      run("backproject -q " + path("y.nrrd") + " --geometry " + path("v.json") + " --like " +
          path("noise.nrrd") + " --quadrature gauss -o " + path("aty.nrrd"));
  ASSERT_EQ(aty.status, 0) << aty.output;
  const auto axs = fvr::io::read_stack(path("ax.nrrd"), kGiB);
  const Volume atys = fvr::io::read_volume(path("aty.nrrd"), kGiB);
  double lhs = 0, rhs = 0, nax = 0, ny = 0;
  for (std::size_t v = 0; v < y.size(); ++v)
    for (std::size_t i = 0; i < y[v].pixels.size(); ++i) {
      lhs += double(axs[v].pixels[i]) * y[v].pixels[i];
      nax += double(axs[v].pixels[i]) * axs[v].pixels[i];
      ny += double(y[v].pixels[i]) * y[v].pixels[i];
    }
  double nx = 0, naty = 0;
  for (std::size_t i = 0; i < x.data.size(); ++i) {
    rhs += double(x.data[i]) * atys.data[i];
    nx += double(x.data[i]) * x.data[i];
    naty += double(atys.data[i]) * atys.data[i];
  }
  const double scale = std::max(std::sqrt(nax * ny), std::sqrt(nx * naty));
  EXPECT_LT(std::abs(lhs - rhs) / scale, 1e-6) << lhs << " " << rhs;
}

TEST_F(TomographyCli, BackprojectNeedsAGrid) {
  fvr::io::write_stack(random_stack(1, 4, 4, 1, 1), path("y.nrrd"));
  std::ofstream(path("v.json"))
      << R"({"pixel_spacing": 1, "size": [4, 4], "views": [{"view_dir": [0, 1, 0], "up": [0, 0, 1]}]})";
  const Result r = run("backproject -q " + path("y.nrrd") + " --geometry " + path("v.json") +
                       " -o " + path("out.nrrd"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_MESSAGE(r, "--like VOLUME or --grid");
  EXPECT_FALSE(fs::exists(path("out.nrrd")));
}

}  // namespace
