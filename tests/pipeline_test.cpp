// The pipeline's stages on their own and together: the source (reading, --nan-as, --hu,
// --background, colour channels) checked voxel by voxel against the formulas, the sink
// writing and reading back, and source -> renderer -> sink against the closed form.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "fvr/io/sink.h"
#include "fvr/io/source.h"
#include "fvr/io/volume_io.h"
#include "fvr/phantom.h"
#include "fvr/renderer.h"
#include "test_volumes.h"

namespace fs = std::filesystem;
using namespace fvr;

namespace {

class Pipeline : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("fvr_pipeline_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // A 10x9x8 volume of CT-like numbers -1000 + i + 10 j + 100 k, spacing (1, 2, 0.5).
  static Volume ct() {
    Volume v({10, 9, 8}, {1, 2, 0.5}, {3, -1, 2});
    for (std::int64_t k = 0; k < 8; ++k)
      for (std::int64_t j = 0; j < 9; ++j)
        for (std::int64_t i = 0; i < 10; ++i)
          v.at(i, j, k) = static_cast<float>(-1000 + i + 10 * j + 100 * k);
    return v;
  }

  // Three float components per voxel, component 0 first (a 3-vector NRRD).
  std::string vector_nrrd(const std::string& name, const std::array<Volume, 3>& c) const {
    return fvr::testing::write_three_component_nrrd(path(name), c, "3-vector");
  }

  fs::path dir_;
};

// The median of the border voxels as border_median defines it: the upper middle of them sorted.
double border_median_of(const Volume& v) {
  std::vector<float> b;
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i)
        if (i == 0 || j == 0 || k == 0 || i == v.size[0] - 1 || j == v.size[1] - 1 ||
            k == v.size[2] - 1)
          b.push_back(v.at(i, j, k));
  std::sort(b.begin(), b.end());
  return b[b.size() / 2];
}

}  // namespace

TEST_F(Pipeline, SourceReadsAndDescribes) {
  const Volume v = ct();
  io::write_volume(v, path("ct.nrrd"));
  io::SourceOptions o;
  o.input = path("ct.nrrd");
  EXPECT_FALSE(io::has_colour(o));
  const io::Source s = io::load_source(o);
  ASSERT_EQ(s.channels.size(), 1u);
  EXPECT_EQ(s.channels[0].data, v.data);
  EXPECT_EQ(s.channels[0].spacing.y, 2);
  EXPECT_EQ(s.channels[0].origin.x, 3);
  EXPECT_EQ(s.description, path("ct.nrrd") + " (10x9x8)");
  EXPECT_TRUE(s.colour.empty());
  // The input is now protected: no sink may overwrite it
  EXPECT_THROW(io::ImageSink(path("ct.nrrd"), {}), UsageError);
}

TEST_F(Pipeline, SourceConvertsHounsfieldAndSubtractsTheBackground) {
  const Volume v = ct();
  io::write_volume(v, path("ct.nrrd"));
  io::SourceOptions o;
  o.input = path("ct.nrrd");
  o.hu = true;
  o.mu_water = 0.02;
  // HU to attenuation: mu_water (1 + HU / 1000), never below 0
  const Volume hu = io::load_volume(o);
  for (std::size_t i = 0; i < v.data.size(); ++i)
    EXPECT_NEAR(hu.data[i], std::max(0.0, 0.02 * (1 + v.data[i] / 1000.0)), 1e-8) << i;
  // A given background, then the border median (computed here from the converted voxels)
  o.background = io::SourceOptions::Background::value;
  o.background_value = 0.01;
  const Volume minus = io::load_volume(o);
  for (std::size_t i = 0; i < v.data.size(); ++i)
    EXPECT_NEAR(minus.data[i], hu.data[i] - 0.01, 1e-8) << i;
  o.background = io::SourceOptions::Background::border_median;
  const double median = border_median_of(hu);
  EXPECT_GT(median, 0);
  const Volume auto_bg = io::load_volume(o);
  for (std::size_t i = 0; i < v.data.size(); ++i)
    EXPECT_NEAR(auto_bg.data[i], hu.data[i] - median, 1e-7) << i;
}

TEST_F(Pipeline, SourceReplacesNonFiniteVoxelsOrRefuses) {
  Volume v = ct();
  v.at(1, 2, 3) = std::numeric_limits<float>::quiet_NaN();
  v.at(4, 4, 4) = std::numeric_limits<float>::infinity();
  v.at(9, 8, 7) = -std::numeric_limits<float>::infinity();
  io::write_volume(v, path("bad.nrrd"));
  io::SourceOptions o;
  o.input = path("bad.nrrd");
  try {
    io::load_volume(o);
    ADD_FAILURE() << "no error for non-finite voxels";
  } catch (const io::NonFiniteVoxels& e) {
    EXPECT_EQ(e.count(), 3);
    EXPECT_EQ(std::string(e.what()), "the volume has 3 NaN or infinite voxels");
  }
  // Replaced first, then converted: the replacement goes through --hu like any voxel
  o.nan_as = -500;
  o.hu = true;
  const Volume fixed = io::load_volume(o);
  EXPECT_NEAR(fixed.at(1, 2, 3), 0.0194 * 0.5, 1e-8);
  EXPECT_NEAR(fixed.at(4, 4, 4), 0.0194 * 0.5, 1e-8);
  EXPECT_NEAR(fixed.at(0, 0, 1), 0.0194 * (1 + (-1000 + 100) / 1000.0), 1e-8);
  o.nan_as = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(io::load_volume(o), UsageError);
}

TEST_F(Pipeline, SourceBuildsPhantoms) {
  io::SourceOptions o;
  o.phantom = "blobs";
  o.phantom_size = 32;
  std::string what;
  EXPECT_EQ(io::load_volume(o, {}, &what).data, blob_phantom(32).data);
  EXPECT_EQ(what, "blobs phantom 32^3");
  o.phantom_size = 4;
  EXPECT_THROW(io::load_volume(o), UsageError);
  o.phantom_size = 32;
  o.phantom = "teapot";
  EXPECT_THROW(io::load_volume(o), UsageError);
}

TEST_F(Pipeline, SourceMapsAScalarVolumeToColour) {
  const Volume v = ct();
  io::write_volume(v, path("ct.nrrd"));
  io::SourceOptions o;
  o.input = path("ct.nrrd");
  o.colormap = "gray";
  EXPECT_TRUE(io::has_colour(o));
  const io::Source s = io::load_source(o);
  ASSERT_EQ(s.channels.size(), 3u);
  // gray over the 0.5 and 99.5 percentiles of the 720 values -1000 + i + 10 j + 100 k
  std::vector<double> sorted(v.data.begin(), v.data.end());
  std::sort(sorted.begin(), sorted.end());
  const auto quantile = [&](double p) {
    const double pos = p * (sorted.size() - 1);
    const auto k = static_cast<std::size_t>(pos);
    return sorted[k] + (pos - k) * (sorted[k + 1] - sorted[k]);
  };
  const double lo = quantile(0.005), hi = quantile(0.995);
  for (std::size_t i = 0; i < v.data.size(); ++i) {
    const double g = std::clamp((v.data[i] - lo) / (hi - lo), 0.0, 1.0);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.channels[c].data[i], g, 1e-6) << i;
  }
  EXPECT_NE(s.colour.find("colour map gray over"), std::string::npos) << s.colour;
  // A transfer function instead: red = value's ramp, green constant, blue nothing
  o.colormap.clear();
  o.transfer_function = TransferFunction{{{-1000, 0, 1, 0}, {0, 2, 1, 0}}};
  o.transfer_function_name = "ramp.json";
  const io::Source t = io::load_source(o);
  ASSERT_EQ(t.channels.size(), 3u);
  for (std::size_t i = 0; i < v.data.size(); ++i) {
    EXPECT_NEAR(t.channels[0].data[i], std::min(2.0, 2 * (v.data[i] + 1000) / 1000.0), 1e-6);
    EXPECT_EQ(t.channels[1].data[i], 1);
    EXPECT_EQ(t.channels[2].data[i], 0);
  }
  EXPECT_EQ(t.colour, "transfer function ramp.json");
  // An unknown map is refused before anything is read
  o.transfer_function.reset();
  o.colormap = "jet";
  o.input = path("missing.nrrd");
  EXPECT_THROW(io::load_source(o), UsageError);
}

TEST_F(Pipeline, SourceReadsThreeComponentsAsChannels) {
  std::array<Volume, 3> c = {ct(), ct(), ct()};
  for (std::size_t i = 0; i < c[0].data.size(); ++i) {
    c[1].data[i] = 2 * c[0].data[i];
    c[2].data[i] = 7;
  }
  io::SourceOptions o;
  o.input = vector_nrrd("rgb.nrrd", c);
  EXPECT_TRUE(io::has_colour(o));
  o.background = io::SourceOptions::Background::value;
  o.background_value = 1;
  const io::Source s = io::load_source(o);
  ASSERT_EQ(s.channels.size(), 3u);
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < c[0].data.size(); ++i)
      ASSERT_EQ(s.channels[k].data[i], c[k].data[i] - 1) << k << " " << i;
  EXPECT_EQ(s.colour, "colour: the file's 3 components");
  // A NaN in one channel is reported with the channel's name
  c[1].data[5] = std::numeric_limits<float>::quiet_NaN();
  o.input = vector_nrrd("nan.nrrd", c);
  try {
    io::load_source(o);
    ADD_FAILURE() << "no error for a NaN voxel";
  } catch (const io::NonFiniteVoxels& e) {
    EXPECT_EQ(std::string(e.what()), "the green channel has 1 NaN or infinite voxels");
  }
  // A missing file has no colour (reading reports it)
  o.input = path("missing.nrrd");
  EXPECT_FALSE(io::has_colour(o));
  EXPECT_THROW(io::load_source(o), Error);
}

TEST_F(Pipeline, SinkWritesWhatReadsBack) {
  Image img(5, 3, 0.7);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = 0.5f * i - 1;
  // Float images: the pixels and their spacing as they are
  io::ImageSink(path("one.nrrd"), {}).write(0, {img});
  const Image back = io::read_image(path("one.nrrd"));
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_NEAR(back.pixel_spacing, 0.7, 1e-9);
  // PNG: window [-1, 6] to 255 .. 0 (dense = dark), 8 bit
  io::OutputOptions png;
  png.window = std::pair{-1.0, 6.0};
  io::ImageSink(path("one.png"), png).write(0, {img});
  const Image grey = io::read_image(path("one.png"));
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    const double t = std::clamp((img.pixels[i] + 1) / 7.0, 0.0, 1.0);
    EXPECT_EQ(grey.pixels[i], static_cast<float>(std::lround((1 - t) * 255))) << i;
  }
  // Frames: one file per view, numbered; colour as three components
  const io::ImageSink frames(path("f_%02d.nrrd"), {}, 3);
  EXPECT_EQ(frames.path(2), path("f_02.nrrd"));
  Image twice = img;
  for (float& p : twice.pixels) p *= 2;
  for (std::size_t i = 0; i < 3; ++i) frames.write(i, {img, twice, img});
  for (const char* name : {"f_00.nrrd", "f_01.nrrd", "f_02.nrrd"}) {
    const auto rgb = io::read_colour_image(path(name));
    EXPECT_EQ(rgb[0].pixels, img.pixels);
    EXPECT_EQ(rgb[1].pixels, twice.pixels);
  }
}

TEST_F(Pipeline, SinkRefusesBeforeWriting) {
  EXPECT_THROW(io::ImageSink(path("x.jpg"), {}), UsageError);
  EXPECT_THROW(io::ImageSink(path("frames.png"), {}, 2), UsageError);  // no frame field
  EXPECT_THROW(io::ImageSink(path("a_%d_%d.png"), {}, 2), UsageError);
  try {
    io::ImageSink(path("missing/x.png"), {});
    ADD_FAILURE() << "no error for a missing folder";
  } catch (const UsageError& e) {
    ADD_FAILURE() << "a missing folder is not a usage error: " << e.what();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  // Non-finite pixels: nothing written
  Image img(4, 4, 1);
  img.pixels[3] = std::numeric_limits<float>::quiet_NaN();
  const io::ImageSink sink(path("nan.nrrd"), {});
  EXPECT_THROW(sink.write(0, {img}), Error);
  EXPECT_FALSE(fs::exists(path("nan.nrrd")));
  img.pixels[3] = 1;
  EXPECT_THROW(sink.write(0, {img, img}), UsageError);  // one channel or three
  EXPECT_FALSE(fs::exists(path("nan.nrrd")));
}

TEST_F(Pipeline, SourceRendererSinkMeetTheClosedForm) {
  // The blob phantom through the whole pipeline, an orbit of oblique views, float frames
  io::SourceOptions source;
  source.phantom = "blobs";
  source.phantom_size = 32;
  io::Source s = io::load_source(source);
  ViewRequest req;
  req.direction = {0.3, 1, 0.2};
  const View base = resolve_view(req, s.channels[0].geometry());
  const Renderer renderer(std::move(s.channels), RenderOptions{});
  const io::ImageSink sink(path("v_%d.nrrd"), {}, 3);
  const std::vector<View> views = orbit_views(base, 3);
  renderer.render(
      views, [&](std::size_t i, std::vector<Image>&& images) { sink.write(i, std::move(images)); });
  const auto blobs = blob_phantom_blobs(32);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Image img = io::read_image(sink.path(i));
    EXPECT_LE(cases::relative_error(img, blob_projection(blobs, views[i])), 1e-3) << i;
  }
}
