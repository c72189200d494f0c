// fvr render in colour: 3-component volumes, --colormap and --tf, colour PNG and float output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "cli_support.h"
#include "fvr/colour.h"
#include "fvr/error.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "fvr/io/transfer_function.h"
#include "fvr/io/volume_io.h"
#include "fvr/phantom.h"
#include "test_volumes.h"

namespace fs = std::filesystem;
using namespace fvr;

namespace {

using fvr::testing::number;

using Result = fvr::testing::CommandResult;

constexpr int kN = 32;  // grid of the test volumes

class ColourCli : public fvr::testing::CliTest {
 protected:
  std::string write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }

  // A hand-written 3-component float NRRD (components fastest) of the three channel volumes.
  std::string rgb_nrrd(const std::string& name, const std::array<Volume, 3>& c,
                       const std::string& kind) const {
    return fvr::testing::write_three_component_nrrd(path(name), c, kind);
  }
};

#define EXPECT_MESSAGE(result, text) \
  EXPECT_NE((result).output.find(text), std::string::npos) << (result).output

// A band-limited blob volume on the kN^3 test grid, scaled.
Volume blobs(unsigned seed, double scale) {
  const VolumeGeometry grid{{kN, kN, kN}, {1, 1, 1}, {0, 0, 0}, {}};
  Volume v = sample_blobs(random_blobs(grid, 3, seed, true), grid);
  for (float& x : v.data) x = static_cast<float>(x * scale);
  return v;
}

Volume zeros() {
  return Volume({kN, kN, kN}, {1, 1, 1});
}

double relative_error(const Image& img, const Image& truth) {
  double err = 0, peak = 0;
  for (std::size_t i = 0; i < truth.pixels.size(); ++i) {
    err = std::max(err, std::abs(double(img.pixels[i]) - truth.pixels[i]));
    peak = std::max(peak, std::abs(double(truth.pixels[i])));
  }
  return err / peak;
}

double mean(const Image& img) {
  double s = 0;
  for (float p : img.pixels) s += p;
  return s / static_cast<double>(img.pixels.size());
}

float max_of(const Image& img) {
  return *std::max_element(img.pixels.begin(), img.pixels.end());
}

}  // namespace

TEST_F(ColourCli, RgbVolumeChannelsKeepTheirOrderInThePng) {
  // Step 1: dense only in red: a red image under --invert, nothing in green or blue.
  const std::string red = rgb_nrrd("red.nrrd", {blobs(1, 1), zeros(), zeros()}, "RGB-color");
  Result r = run("render " + red + " --invert -o " + path("red.png"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_MESSAGE(r, "3 components");
  auto png = io::read_colour_image(path("red.png"));
  EXPECT_EQ(png[0].width, kN);
  EXPECT_GE(max_of(png[0]), 250);
  EXPECT_EQ(max_of(png[1]), 0);
  EXPECT_EQ(max_of(png[2]), 0);
  // Step 2: red > green > blue in density orders the channels alike, reversed without --invert.
  const std::string mix =
      rgb_nrrd("mix.nrrd", {blobs(1, 1), blobs(2, 0.4), blobs(3, 0.1)}, "RGB-color");
  ASSERT_EQ(run("render " + mix + " --invert -o " + path("inv.png")).status, 0);
  png = io::read_colour_image(path("inv.png"));
  EXPECT_GT(mean(png[0]), mean(png[1]));
  EXPECT_GT(mean(png[1]), mean(png[2]));
  RecordProperty("inverted_means",
                 number(mean(png[0])) + " " + number(mean(png[1])) + " " + number(mean(png[2])));
  ASSERT_EQ(run("render " + mix + " -o " + path("dark.png")).status, 0);
  png = io::read_colour_image(path("dark.png"));
  EXPECT_LT(mean(png[0]), mean(png[1]));
  EXPECT_LT(mean(png[1]), mean(png[2]));
  RecordProperty("dark_means",
                 number(mean(png[0])) + " " + number(mean(png[1])) + " " + number(mean(png[2])));
}

TEST_F(ColourCli, FloatChannelsEqualScalarRenders) {
  // The colour render of a 3-vector volume against three scalar renders of its channels.
  const std::array<Volume, 3> c = {blobs(4, 1), blobs(5, 0.5), blobs(6, 2)};
  const std::string f = rgb_nrrd("vec.nrrd", c, "3-vector");
  const std::string view = " --view-dir 1,2,0.5 --up 0,0.3,1 --size 40x36 ";
  Result r = run("render " + f + view + "-o " + path("c.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto colour = io::read_colour_image(path("c.nrrd"));
  for (int k = 0; k < 3; ++k) {
    const std::string scalar = path("s" + std::to_string(k) + ".nrrd");
    io::write_volume(c[k], scalar);
    const std::string out = path("s" + std::to_string(k) + "_out.nrrd");
    ASSERT_EQ(run("render " + scalar + view + "-o " + out).status, 0);
    const Image truth = io::read_image(out);
    ASSERT_EQ(colour[k].width, 40);
    ASSERT_EQ(colour[k].height, 36);
    const double e = relative_error(colour[k], truth);
    EXPECT_LE(e, 1e-5) << "channel " << k;
    EXPECT_GT(max_of(truth), 1.0);
    RecordProperty("channel_error_" + std::to_string(k), number(e));
  }
  // The same channels in a TIFF and a MetaImage.
  for (const char* ext : {".tif", ".mha", ".nii.gz"}) {
    ASSERT_EQ(run("render " + f + view + "-o " + path(std::string("c") + ext)).status, 0) << ext;
    const auto again = io::read_colour_image(path(std::string("c") + ext));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(again[k].pixels, colour[k].pixels) << ext;
  }
  // Depth-cued and shaded: each channel lit as its scalar render is
  const std::string lit = view + "--depth-cue 0.8 --shade 1,-0.5,1,0.2 ";
  ASSERT_EQ(run("render " + f + lit + "-o " + path("lit.nrrd")).status, 0);
  const auto lit_colour = io::read_colour_image(path("lit.nrrd"));
  for (int k = 0; k < 3; ++k) {
    const std::string out = path("lit" + std::to_string(k) + ".nrrd");
    ASSERT_EQ(run("render " + path("s" + std::to_string(k) + ".nrrd") + lit + "-o " + out).status,
              0);
    const Image truth = io::read_image(out);
    EXPECT_LE(relative_error(lit_colour[k], truth), 1e-5) << "lit channel " << k;
    EXPECT_GT(relative_error(lit_colour[k], colour[k]), 0.05) << "lighting changed nothing";
  }
}

TEST_F(ColourCli, PngUsesOneWindowForTheThreeChannels) {
  const std::string f = rgb_nrrd("w.nrrd", {blobs(7, 1), blobs(8, 0.6), zeros()}, "RGB-color");
  ASSERT_EQ(run("render " + f + " -o " + path("wf.nrrd")).status, 0);
  const auto flt = io::read_colour_image(path("wf.nrrd"));
  // Step 1: auto window over all three channels, dense = dark.
  ASSERT_EQ(run("render " + f + " -o " + path("auto.png")).status, 0);
  const auto [lo, hi] = io::auto_window(flt);
  auto png = io::read_colour_image(path("auto.png"));
  double worst = 0;
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < flt[k].pixels.size(); ++i) {
      const double v = std::clamp((flt[k].pixels[i] - lo) / (hi - lo), 0.0, 1.0);
      worst = std::max(worst, std::abs(png[k].pixels[i] - 255 * (1 - v)));
    }
  EXPECT_LE(worst, 0.5 + 1e-9);
  RecordProperty("auto_window_worst_level", number(worst));
  // Step 2: an explicit window and --invert, 16 bits.
  ASSERT_EQ(run("render " + f + " --window 1,4 --invert --bit-depth 16 -o " + path("w.png")).status,
            0);
  png = io::read_colour_image(path("w.png"));
  worst = 0;
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < flt[k].pixels.size(); ++i) {
      const double v = std::clamp((flt[k].pixels[i] - 1.0) / 3.0, 0.0, 1.0);
      worst = std::max(worst, std::abs(png[k].pixels[i] - 65535 * v));
    }
  EXPECT_LE(worst, 0.5 + 1e-9);
  RecordProperty("window_16bit_worst_level", number(worst));
  EXPECT_EQ(max_of(png[2]), 0);  // blue is empty, below the window
}

TEST_F(ColourCli, ColormapHotOnTheBlobPhantom) {
  const Result r =
      run("render --phantom blobs --size-3d 32 --colormap hot --invert -o " + path("hot.png"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_MESSAGE(r, "colour map hot");
  const auto png = io::read_colour_image(path("hot.png"));
  EXPECT_NE(png[0].pixels, png[1].pixels);
  EXPECT_NE(png[1].pixels, png[2].pixels);
  // Hot runs black, red, yellow, white: red leads green, green leads blue.
  EXPECT_GT(mean(png[0]), mean(png[1]));
  EXPECT_GT(mean(png[1]), mean(png[2]));
  // Raysum per channel is fine, and close to the Fourier channels.
  ASSERT_EQ(run("render --phantom blobs --size-3d 32 --colormap hot -o " + path("f.nrrd")).status,
            0);
  const Result rs = run("render --phantom blobs --size-3d 32 --colormap hot --method raysum -o " +
                        path("r.nrrd"));
  ASSERT_EQ(rs.status, 0) << rs.output;
  EXPECT_MESSAGE(rs, "raysum");
  const auto f = io::read_colour_image(path("f.nrrd")), s = io::read_colour_image(path("r.nrrd"));
  for (int k = 0; k < 3; ++k) {
    const double e = relative_error(s[k], f[k]);
    EXPECT_LE(e, 1e-2) << "channel " << k;
    RecordProperty("raysum_vs_fourier_" + std::to_string(k), number(e));
  }
  // An orbit numbers its colour frames like grey ones, all of the size that holds the cube in
  // every frame: turned by 120 degrees it spans 32 (cos 60 + sin 60) = 43.7 voxels.
  ASSERT_EQ(
      run("render --phantom blobs --size-3d 32 --colormap bone --orbit 3 -o " + path("o_%02d.png"))
          .status,
      0);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(io::read_colour_image(path("o_0" + std::to_string(i) + ".png"))[0].width, 44);
  EXPECT_FALSE(fs::exists(path("o_03.png")));
}

TEST_F(ColourCli, TransferFunctionFileMatchesTheLibrary) {
  // A scalar volume through --tf against the channel volumes made by the library.
  const std::string json = R"({"points": [[0.05, 0, 0, 0], [0.5, 1, 0.2, 0], [1.5, 0, 1, 3]]})";
  const std::string tf = write_text("tf.json", json);
  const Volume v = blobs(9, 1);
  const std::string f = path("scalar.nrrd");
  io::write_volume(v, f);
  ASSERT_EQ(run("render " + f + " --view-dir 1,1,0 --tf " + tf + " -o " + path("c.nrrd")).status,
            0);
  const auto colour = io::read_colour_image(path("c.nrrd"));
  const auto channels = apply_transfer_function(v, io::parse_transfer_function(json));
  for (int k = 0; k < 3; ++k) {
    const std::string scalar = path("ch" + std::to_string(k) + ".nrrd");
    io::write_volume(channels[k], scalar);
    ASSERT_EQ(run("render " + scalar + " --view-dir 1,1,0 -o " + path("t.nrrd")).status, 0);
    const double e = relative_error(colour[k], io::read_image(path("t.nrrd")));
    EXPECT_LE(e, 1e-5) << k;
    RecordProperty("tf_channel_error_" + std::to_string(k), number(e));
  }
}

TEST_F(ColourCli, Errors) {
  const std::string base = "render --phantom blobs --size-3d 32 -o " + path("x.png") + " ";
  // A missing --tf file is a runtime error naming it.
  Result r = run(base + "--tf " + path("missing.json"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "missing.json");
  // Malformed contents are usage errors naming the file and the problem.
  const std::pair<const char*, const char*> bad[] = {
      {"{\"points\": [[0, 1, 1, 1]", "not valid JSON"},
      {"{\"pts\": []}", "no \"points\""},
      {"{\"points\": [[0, 1, 1]]}", "point 1"},
      {"{\"points\": [[1, 0, 0, 0], [1, 1, 1, 1]]}", "values must increase"},
      {"{\"points\": [[0, -1, 0, 0]]}", "negative density"}};
  for (const auto& [json, text] : bad) {
    r = run(base + "--tf " + write_text("bad.json", json));
    EXPECT_EQ(r.status, 2) << json;
    EXPECT_MESSAGE(r, text);
    EXPECT_MESSAGE(r, "bad.json");
  }
  // Unknown colour maps list the known ones; --colormap and --tf exclude each other.
  r = run(base + "--colormap jet");
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "jet");
  EXPECT_MESSAGE(r, "viridis");
  r = run(base + "--colormap hot --tf " + write_text("ok.json", "{\"points\": [[0, 1, 1, 1]]}"));
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "excludes");
  // A colour map needs a scalar volume.
  const std::string rgb = rgb_nrrd("rgb.nrrd", {blobs(1, 1), zeros(), zeros()}, "RGB-color");
  r = run("render " + rgb + " --colormap hot -o " + path("x.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "3 components");
  // Four components are neither scalar nor colour.
  {
    std::ofstream out(path("four.nrrd"), std::ios::binary);
    out << "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 4 8 8 8\nkinds: RGBA-color domain "
           "domain domain\nencoding: raw\n\n"
        << std::string(4 * 512, '\x20');
  }
  r = run("render " + path("four.nrrd") + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "4 components");
  EXPECT_THROW(io::read_volume_channels(path("four.nrrd"), 1 << 30), Error);
  EXPECT_EQ(io::read_volume_channels(rgb, 1 << 30).size(), 3u);
  EXPECT_THROW(io::read_volume(rgb, 1 << 30), Error);  // scalar reading still refuses RGB
  EXPECT_FALSE(fs::exists(path("x.png")));
}
