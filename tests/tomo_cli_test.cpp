// fvr render's stacks and view lists (--stack, --geometry, --tilt-axis, --arc, --random-views)
// and the input checks of fvr reconstruct, through the binary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.h"
#include "fvr/ctf.h"
#include "fvr/image.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "fvr/io/stack.h"
#include "fvr/io/star.h"
#include "fvr/io/view_list.h"
#include "fvr/io/volume_io.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fs = std::filesystem;
using fvr::Ctf;
using fvr::Image;
using fvr::Vec3;
using fvr::View;

namespace {

using Result = fvr::testing::CommandResult;

constexpr std::size_t kGiB = std::size_t{1} << 30;
const std::string kVolume = "--phantom blobs --size-3d 32 -q";

#define EXPECT_MESSAGE(result, text) \
  EXPECT_NE((result).output.find(text), std::string::npos) << (result).output

std::string text_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// max |a - b| / max |b| over two images of one size.
double relative_difference(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.pixels.size() != b.pixels.size()) return 1;
  double diff = 0, top = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    diff = std::max(diff, std::abs(double(a.pixels[i]) - b.pixels[i]));
    top = std::max(top, std::abs(double(b.pixels[i])));
  }
  return diff / top;
}

std::string vec(Vec3 v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v.x, v.y, v.z);
  return buf;
}

// The view flags that render exactly this view.
std::string view_flags(const View& v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " --size %dx%d --pixel-spacing %.17g", v.width, v.height,
                v.pixel_spacing);
  return "--view-dir " + vec(v.direction) + " --up " + vec(v.up) + " --center " + vec(v.center) +
         buf;
}

std::vector<View> views_of(const std::string& path) {
  fvr::VolumeGeometry unused;
  unused.size = {1, 1, 1};
  return fvr::io::resolve_views(fvr::io::read_view_list(path), unused);
}

class StackCli : public fvr::testing::CliTest {
 protected:
  Result render(const std::string& args) const { return run("render " + kVolume + " " + args); }
  bool exists(const std::string& name) const { return fs::exists(path(name)); }
};

TEST_F(StackCli, OrbitStackAndItsGeometryRenderTheSamePixelsAgain) {
  const Result first =
      render("--orbit 8 --azimuth 7 --stack " + path("s.nrrd") + " --geometry " + path("v.json"));
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_FALSE(exists("fvr.png"));  // -o is optional with --stack
  const std::string geometry = text_of(path("v.json"));
  const Result again = render("--geometry " + path("v.json") + " --stack " + path("t.mrcs"));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(text_of(path("v.json")), geometry);  // read, never written over
  const auto s = fvr::io::read_stack(path("s.nrrd"), kGiB);
  const auto t = fvr::io::read_stack(path("t.mrcs"), kGiB);
  ASSERT_EQ(s.size(), 8u);
  ASSERT_EQ(t.size(), 8u);
  for (std::size_t i = 0; i < s.size(); ++i)
    EXPECT_LT(relative_difference(t[i], s[i]), 1e-6) << "view " << i;
}

// Views written as RELION particles (poses from the views) render the same pixels again, and
// a render from particles writes its stack's own STAR file beside it; its STAR needs a stack.
TEST_F(StackCli, ParticleStarFilesRenderTheSamePixelsAgain) {
  const Result no_stack =
      render("--orbit 3 -o " + path("f_%d.png") + " --geometry " + path("p.star"));
  EXPECT_EQ(no_stack.status, 2);
  EXPECT_MESSAGE(no_stack, "give --stack");
  EXPECT_FALSE(exists("p.star"));
  const Result first = render("--random-views 5 --seed 9 --size 40x40 --stack " + path("s.mrcs") +
                              " --geometry " + path("p.star"));
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string star = text_of(path("p.star"));
  EXPECT_NE(star.find("data_optics"), std::string::npos);
  EXPECT_NE(star.find("5@" + path("s.mrcs")), std::string::npos);
  const Result again = render("--geometry " + path("p.star") + " --stack " + path("t.mrcs"));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(text_of(path("p.star")), star);  // read, never written over
  EXPECT_NE(text_of(path("t.star")).find("1@" + path("t.mrcs")), std::string::npos);
  const auto s = fvr::io::read_stack(path("s.mrcs"), kGiB);
  const auto t = fvr::io::read_stack(path("t.mrcs"), kGiB);
  ASSERT_EQ(s.size(), 5u);
  ASSERT_EQ(t.size(), 5u);
  for (std::size_t i = 0; i < s.size(); ++i)
    EXPECT_LT(relative_difference(t[i], s[i]), 1e-6) << "view " << i;
  // The stack's STAR file may not be the input
  const Result clash = render("--geometry " + path("t.star") + " --stack " + path("t.mrcs"));
  EXPECT_EQ(clash.status, 2) << clash.output;
  // A particle beyond its stack is refused with its place
  std::ofstream(path("short.star"))
      << text_of(path("p.star")) << "6@" << path("s.mrcs") << " 1 2 3 0 0 1\n";
  const Result beyond =
      run("backproject --geometry " + path("short.star") + " -o " + path("b.nrrd") + " -q");
  EXPECT_EQ(beyond.status, 1) << beyond.output;
  EXPECT_MESSAGE(beyond, "image 6 of");
  EXPECT_FALSE(exists("b.nrrd"));
}

// --ctf applies each particle's CTF (its defocus with its optics group's microscope), as
// --defocus and the microscope's flags apply one; the CTF is refused where it cannot act.
TEST_F(StackCli, ParticleCtfsAreEachViewsOwn) {
  std::ofstream(path("p.star")) << R"(
data_optics
loop_
_rlnOpticsGroup
_rlnImagePixelSize
_rlnImageSize
_rlnVoltage
_rlnSphericalAberration
_rlnAmplitudeContrast
1 1.0 32 200 2.0 0.07
data_particles
loop_
_rlnImageName
_rlnAngleRot
_rlnAngleTilt
_rlnAnglePsi
_rlnOriginXAngst
_rlnOriginYAngst
_rlnDefocusU
_rlnDefocusV
_rlnDefocusAngle
_rlnOpticsGroup
1@x.mrcs 10 60 -30 1.5 -0.5 9000 8000 25 1
2@x.mrcs -70 120 80 0 2 4000 4500 -10 1
)";
  ASSERT_EQ(render("--geometry " + path("p.star") + " --ctf --stack " + path("c.mrcs")).status, 0);
  ASSERT_EQ(render("--geometry " + path("p.star") + " --stack " + path("n.mrcs")).status, 0);
  const auto c = fvr::io::read_stack(path("c.mrcs"), kGiB);
  const auto n = fvr::io::read_stack(path("n.mrcs"), kGiB);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_GT(relative_difference(c[0], n[0]), 0.1);  // the CTF changes the image
  // Particle 2 alone, its CTF from the flags: the same image
  std::string one = text_of(path("p.star"));
  one = one.substr(0, one.find("1@x.mrcs")) + "2@x.mrcs -70 120 80 0 2 4000 4500 -10 1\n";
  std::ofstream(path("one.star")) << one;
  const Result flags = render("--geometry " + path("one.star") + " --stack " + path("f.mrcs") +
                              " --defocus 4000,4500,-10 --voltage 200 --cs 2 "
                              "--amplitude-contrast 0.07");
  ASSERT_EQ(flags.status, 0) << flags.output;
  const auto f = fvr::io::read_stack(path("f.mrcs"), kGiB);
  EXPECT_LT(relative_difference(f[0], c[1]), 1e-6);
  // Phase-flipped: each image of the CTF's stack flipped on its box, and the STAR file written
  // beside the stack says so, which a render of it takes up without the flag
  ASSERT_EQ(
      render("--geometry " + path("p.star") + " --ctf --phase-flip --stack " + path("pf.mrcs"))
          .status,
      0);
  EXPECT_NE(text_of(path("pf.star")).find("_rlnCtfDataArePhaseFlipped"), std::string::npos);
  const auto pf = fvr::io::read_stack(path("pf.mrcs"), kGiB);
  const std::vector<Ctf> cs = fvr::io::particle_ctfs(fvr::io::read_particles(path("p.star")), "p");
  for (int i = 0; i < 2; ++i) {
    Image flipped = c[i];
    fvr::phase_flip(cs[i], flipped.width, flipped.height, flipped.pixel_spacing,
                    flipped.pixels.data());
    EXPECT_LT(relative_difference(pf[i], flipped), 1e-6) << i;
    EXPECT_GT(relative_difference(pf[i], c[i]), 1e-2) << i;
  }
  ASSERT_EQ(render("--geometry " + path("pf.star") + " --ctf --stack " + path("again.mrcs")).status,
            0);
  const auto again = fvr::io::read_stack(path("again.mrcs"), kGiB);
  EXPECT_LT(relative_difference(again[1], pf[1]), 1e-6);
  const std::pair<std::string, std::string> refused[] = {
      {"--orbit 2 --phase-flip --stack " + path("e.mrcs"), "--phase-flip takes the sign off"},
      {"--orbit 2 --ctf --stack " + path("e.mrcs"), "--ctf applies the CTFs"},
      {"--geometry " + path("p.star") + " --ctf --defocus 1000 --stack " + path("e.mrcs"),
       "not both"},
      {"--defocus 1000 --quadrature lattice -o " + path("e.png"), "not with --quadrature lattice"},
      {"--defocus 1000,2000,3,4 -o " + path("e.png"), "--defocus: U[,V[,ANGLE]]"},
      {"--defocus 1000 --amplitude-contrast 1 -o " + path("e.png"), "amplitude contrast"}};
  for (const auto& [args, message] : refused) {
    const Result r = render(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_MESSAGE(r, message);
  }
  EXPECT_FALSE(exists("e.mrcs"));
  EXPECT_FALSE(exists("e.png"));
}

TEST_F(StackCli, EachStackViewIsTheSingleViewRenderOfItsFlags) {
  ASSERT_EQ(
      render("--orbit 4 --azimuth 10 --stack " + path("s.nrrd") + " --geometry " + path("v.json"))
          .status,
      0);
  const auto stack = fvr::io::read_stack(path("s.nrrd"), kGiB);
  const auto views = views_of(path("v.json"));
  ASSERT_EQ(stack.size(), 4u);
  ASSERT_EQ(views.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    // The orbit's view i is the base view turned by 90 i degrees: --azimuth 10 + 90 i.
    const std::string one = path("az" + std::to_string(i) + ".nrrd");
    const Result r = render("--azimuth " + std::to_string(10 + 90 * i) + " -o " + one);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_LT(relative_difference(fvr::io::read_image(one), stack[i]), 1e-5) << "view " << i;
    // And the same view from its geometry entry's flags.
    const std::string flagged = path("flags" + std::to_string(i) + ".nrrd");
    ASSERT_EQ(render(view_flags(views[i]) + " -o " + flagged).status, 0);
    EXPECT_LT(relative_difference(fvr::io::read_image(flagged), stack[i]), 1e-5) << "view " << i;
  }
}

TEST_F(StackCli, TiltAxisViewsArePerpendicularToTheAxisAndEvenlyTurned) {
  const Result r = render("--tilt-axis 1,1,0 --orbit 6 --stack " + path("t.tif") + " --geometry " +
                          path("t.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto views = views_of(path("t.json"));
  ASSERT_EQ(views.size(), 6u);
  const Vec3 axis{1 / std::sqrt(2.0), 1 / std::sqrt(2.0), 0};
  // The first view: the default direction (0, 1, 0) made perpendicular to the axis.
  const Vec3 first{-1 / std::sqrt(2.0), 1 / std::sqrt(2.0), 0};
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(views[0].direction[a], first[a], 1e-12);
  for (std::size_t i = 0; i < views.size(); ++i) {
    EXPECT_NEAR(fvr::dot(views[i].direction, axis), 0, 1e-12) << "view " << i;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(views[i].up[a], axis[a], 1e-12) << "view " << i;
    EXPECT_NEAR(fvr::dot(views[i].direction, views[0].direction), std::cos(M_PI / 3 * i), 1e-12);
  }
  EXPECT_EQ(fvr::io::read_stack(path("t.tif"), kGiB).size(), 6u);
}

TEST_F(StackCli, ArcSpreadsTheOrbitOverItsDegrees) {
  ASSERT_EQ(render("--orbit 4 --arc 180 --stack " + path("a.mha") + " --geometry " + path("a.json"))
                .status,
            0);
  const auto views = views_of(path("a.json"));
  ASSERT_EQ(views.size(), 4u);
  for (std::size_t i = 0; i < views.size(); ++i)
    EXPECT_NEAR(fvr::dot(views[i].direction, views[0].direction), std::cos(M_PI / 4 * i), 1e-12);
}

TEST_F(StackCli, RandomViewsAreUnitOrthogonalRepeatableAndRenderAsTheirFlags) {
  ASSERT_EQ(render("--random-views 5 --seed 3 --stack " + path("r.nrrd") + " --geometry " +
                   path("r.json"))
                .status,
            0);
  ASSERT_EQ(render("--random-views 5 --seed 3 --geometry " + path("same.json") + " --stack " +
                   path("same.nrrd"))
                .status,
            0);
  ASSERT_EQ(render("--random-views 5 --seed 4 --geometry " + path("other.json") + " --stack " +
                   path("other.nrrd"))
                .status,
            0);
  EXPECT_EQ(text_of(path("r.json")), text_of(path("same.json")));
  EXPECT_NE(text_of(path("r.json")), text_of(path("other.json")));
  const auto views = views_of(path("r.json"));
  const auto stack = fvr::io::read_stack(path("r.nrrd"), kGiB);
  ASSERT_EQ(views.size(), 5u);
  ASSERT_EQ(stack.size(), 5u);
  for (std::size_t i = 0; i < views.size(); ++i) {
    EXPECT_NEAR(fvr::norm(views[i].direction), 1, 1e-12);
    EXPECT_NEAR(fvr::dot(views[i].direction, views[i].up), 0, 1e-12);
    EXPECT_EQ(views[i].width, views[0].width);
    const std::string one = path("one" + std::to_string(i) + ".nrrd");
    ASSERT_EQ(render(view_flags(views[i]) + " -o " + one).status, 0);
    EXPECT_LT(relative_difference(fvr::io::read_image(one), stack[i]), 1e-5) << "view " << i;
  }
}

TEST_F(StackCli, ContradictingFlagsAreUsageErrorsAndWriteNothing) {
  ASSERT_EQ(render("--orbit 3 --geometry " + path("v.json") + " -o " + path("f%d.nrrd")).status, 0);
  const std::string geometry = text_of(path("v.json"));
  const std::string s = " --stack " + path("s.nrrd");
  const std::pair<std::string, std::string> cases[] = {
      {"--geometry " + path("v.json") + " --size 16x16" + s, "leave out --size"},
      {"--geometry " + path("v.json") + " --orbit 3" + s, "leave out --orbit"},
      {"--random-views 3 --orbit 3" + s, "leave out --orbit"},
      {"--random-views 0" + s, "--random-views: must be 1"},
      {"--seed 3" + s, "--seed needs --random-views"},
      {"--arc 180" + s, "--arc needs --orbit"},
      {"--orbit 2 --arc 0" + s, "--arc"},
      {"--tilt-axis 0,0,0" + s, "zero vector"},
      {"--tilt-axis 1,2" + s, "expected three numbers"},
      {"--tilt-axis 1,0,0 --up 0,1,0" + s, "leave out --up"},
      {"--stack " + path("s.png"), "unsupported extension"},
      {"--colormap hot" + s, "colour"},
      {"--orbit 2 --geometry " + path("new.txt") + s,
       "a view list is a .json or a RELION .star file"},
      {"--geometry " + path("v.json") + " -o " + path("one.nrrd") + s, "frame-number field"},
      {"--orbit 2 --stack " + path("v.json"), "unsupported extension"},
      {"-o " + path("s.nrrd") + s, "--stack names the same file as -o"},
  };
  for (const auto& [args, message] : cases) {
    const Result r = render(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_MESSAGE(r, message);
    EXPECT_FALSE(exists("s.nrrd")) << args;
    EXPECT_FALSE(exists("new.txt")) << args;
  }
  EXPECT_EQ(text_of(path("v.json")), geometry);
}

TEST_F(StackCli, OrbitViewsOfAnElongatedVolumeAllHoldItsWholeProjection) {
  // 8 x 24 x 8 voxels, long in y: the first view (along +y) sees 8 voxels across, the second
  // (turned 90 degrees about z) 24; one size for the stack must hold the second uncropped
  fvr::Volume v({8, 24, 8}, {1, 1, 1});
  for (long z = 2; z < 6; ++z)
    for (long y = 1; y < 23; ++y)
      for (long x = 2; x < 6; ++x) v.at(x, y, z) = 1;
  fvr::io::write_volume(v, path("long.nrrd"));
  const Result r = run("render " + path("long.nrrd") + " -q --orbit 4 --stack " + path("s.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto stack = fvr::io::read_stack(path("s.nrrd"), kGiB);
  ASSERT_EQ(stack.size(), 4u);
  EXPECT_GE(stack[0].width, 24);
  for (int i = 0; i < 4; ++i) {
    const std::string one = path("one" + std::to_string(i) + ".nrrd");
    ASSERT_EQ(
        run("render " + path("long.nrrd") + " -q --azimuth " + std::to_string(90 * i) + " --size " +
            std::to_string(stack[i].width) + "x" + std::to_string(stack[i].height) + " -o " + one)
            .status,
        0);
    EXPECT_LT(relative_difference(fvr::io::read_image(one), stack[i]), 1e-5) << "view " << i;
    // The image holds all of the projection: its integral is the voxels' (22 * 4 * 4)
    double sum = 0;
    for (float p : stack[i].pixels) sum += p;
    EXPECT_NEAR(sum * stack[i].pixel_spacing * stack[i].pixel_spacing, 22 * 4 * 4, 0.02 * 352)
        << "view " << i;
  }
}

TEST_F(StackCli, AStackNeverOverwritesTheInputVolume) {
  fvr::Volume v({8, 8, 8}, {1, 1, 1});
  v.at(4, 4, 4) = 1;
  fvr::io::write_volume(v, path("vol.nrrd"));
  const std::string before = text_of(path("vol.nrrd"));
  const Result r = run("render " + path("vol.nrrd") + " -q --stack " + path("vol.nrrd"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_MESSAGE(r, "refusing to write");
  EXPECT_EQ(text_of(path("vol.nrrd")), before);
}

TEST_F(StackCli, ABadViewListIsARuntimeErrorNamingTheView) {
  std::ofstream(path("bad.json"))
      << R"({"pixel_spacing": 1, "size": [8, 8], "views": [)"
         R"({"view_dir": [0, 1, 0], "up": [0, 0, 1]}, {"view_dir": [0, 0, 1], "up": [0, 0, 3]}]})";
  const Result r = render("--geometry " + path("bad.json") + " --stack " + path("s.nrrd"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_MESSAGE(r, "view 1: the up vector is parallel");
  EXPECT_FALSE(exists("s.nrrd"));
}

TEST_F(StackCli, InfoPrintsTheVoxelSizeOfAnMrcMap) {
  fvr::Volume v({6, 5, 4}, {1.06, 1.06, 2.12}, {10, 20, 30});
  fvr::io::write_volume(v, path("map.map"));
  const Result r = run("info " + path("map.map"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_MESSAGE(r, "MRC");
  EXPECT_MESSAGE(r, "spacing      1.06 1.06 2.12");
  EXPECT_MESSAGE(r, "origin       10 20 30");
}

// ---------------------------------------------------------------------------------------------
// fvr reconstruct refuses bad input before any work: exit 1 (runtime) or 2 (usage), no output.

class TomographyInputCli : public fvr::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    ASSERT_EQ(run("render " + kVolume + " --orbit 4 --stack " + path("s.nrrd") + " --geometry " +
                  path("v.json"))
                  .status,
              0);
  }
  Result reconstruct(const std::string& args) const {
    return run("reconstruct -q " + args + " -o " + path("out.nrrd"));
  }
  bool output_written() const { return fs::exists(path("out.nrrd")); }
};

TEST_F(TomographyInputCli, StackAndGeometryThatDisagreeAreRefused) {
  // A stack of another size, one of another view count, one with NaN pixels.
  std::vector<Image> small(4, Image(5, 5, 1));
  fvr::io::write_stack(small, path("small.nrrd"));
  const auto views = fvr::io::read_stack(path("s.nrrd"), kGiB);
  fvr::io::write_stack({views[0], views[1], views[2]}, path("three.nrrd"));
  fvr::Volume nan({views[0].width, views[0].height, 4}, {1, 1, 1});
  nan.data[3] = std::numeric_limits<float>::quiet_NaN();
  fvr::io::write_volume(nan, path("nan.nrrd"));
  Image wide = views[0];
  wide.pixel_spacing = 2;
  fvr::io::write_stack({wide, wide, wide, wide}, path("wide.nrrd"));
  const std::string g = " --geometry " + path("v.json") + " --grid 8,8,8 --spacing 1";
  const std::pair<std::string, std::string> cases[] = {
      {path("small.nrrd") + g, "holds images of 5x5"},
      {path("three.nrrd") + g, "holds 3 views"},
      {path("nan.nrrd") + g, "1 NaN or infinite pixels"},
      {path("wide.nrrd") + g, "pixel spacing 2"},
      {path("s.nrrd") + " --geometry " + path("v.json") +
           " --grid 100000,100000,100000 --spacing 1",
       "needs"},
      {path("missing.nrrd") + g, "missing.nrrd"},
  };
  for (const auto& [args, message] : cases) {
    const Result r = reconstruct(args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.output;
    EXPECT_MESSAGE(r, message);
    EXPECT_FALSE(output_written()) << args;
  }
}

TEST_F(TomographyInputCli, DegenerateViewsAreRefused) {
  std::ofstream(path("bad.json"))
      << R"({"pixel_spacing": 1, "size": [32, 32], "views": [)"
         R"({"view_dir": [0, 1, 0], "up": [0, 0, 1]}, {"view_dir": [0, 0, 0], "up": [0, 0, 1]},)"
         R"({"view_dir": [1, 0, 0], "up": [0, 0, 1]}, {"view_dir": [1, 1, 0], "up": [0, 0, 1]}]})";
  const Result r = reconstruct(path("s.nrrd") + " --geometry " + path("bad.json"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_MESSAGE(r, "view 1: the view direction is the zero vector");
  EXPECT_FALSE(output_written());
}

TEST_F(TomographyInputCli, BadFlagsAreUsageErrors) {
  const std::string in = path("s.nrrd") + " --geometry " + path("v.json");
  const std::pair<std::string, std::string> cases[] = {
      {in + " --method fourier --iterations 5", "--method fourier is one pass"},
      {in + " --method fourier --no-precondition", "--no-precondition are for cg"},
      {in + " --iterations 0", "--iterations"},
      {in + " --tikhonov -1", "--tikhonov"},
      {in + " --grid 8,8,8", "--grid needs --spacing"},
      {in + " --grid 8,8 --spacing 1", "--grid"},
      {in + " --grid 8,8,8 --spacing 0", "--spacing"},
      {in + " --like " + path("s.nrrd") + " --grid 8,8,8 --spacing 1", "excludes"},
      {in + " --kernel trilinear --tolerance 1e-4", "--tolerance"},
      {in + " --threads -1", "--threads"},
      {in + " --wiener 2", "--wiener weighs the images of --method fourier --ctf"},
      {in + " --method fourier --ctf --wiener 0", "must be fit or a positive SNR"},
      {in + " --phase-flip", "--phase-flip requires --ctf"},
  };
  for (const auto& [args, message] : cases) {
    const Result r = reconstruct(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_MESSAGE(r, message);
    EXPECT_FALSE(output_written()) << args;
  }
  // The output may not be an input, nor of a format that cannot be written.
  const Result self = run("reconstruct -q " + in + " -o " + path("s.nrrd"));
  EXPECT_EQ(self.status, 2) << self.output;
  EXPECT_MESSAGE(self, "refusing to write");
  const Result png = run("reconstruct -q " + in + " -o " + path("out.png"));
  EXPECT_EQ(png.status, 2) << png.output;
  EXPECT_MESSAGE(png, "unsupported file extension");
}

}  // namespace
