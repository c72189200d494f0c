// Colour (paper section 6): transfer functions, colour maps, and colour renderings as three
// scalar renderings of the channel volumes. Their JSON form: transfer_function_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "blob_cases.h"
#include "fvr/colour.h"
#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"
#include "test_volumes.h"

using namespace fvr;

namespace {

using fvr::testing::number;

// The transfer function applied independently of the library: a linear scan for the segment.
std::array<double, 3> reference_tf(const std::vector<std::array<double, 4>>& pts, double v) {
  std::array<double, 4> p = pts.front();
  if (v > pts.back()[0]) p = pts.back();
  for (std::size_t s = 0; s + 1 < pts.size(); ++s) {
    if (v > pts[s][0] && v <= pts[s + 1][0]) {
      const double t = (v - pts[s][0]) / (pts[s + 1][0] - pts[s][0]);
      for (int c = 1; c < 4; ++c) p[c] = (1 - t) * pts[s][c] + t * pts[s + 1][c];
    }
  }
  return {p[1], p[2], p[3]};
}

double max_abs(const Image& img) {
  double m = 0;
  for (float p : img.pixels) m = std::max(m, std::abs(double(p)));
  return m;
}

}  // namespace

TEST(Colour, InterpolatesAndClamps) {
  TransferFunction tf;
  tf.points = {{0, 0, 0, 0}, {1, 1, 0.5, 0}, {3, 1, 1, 2}};
  const std::pair<double, std::array<double, 3>> cases[] = {
      {-5, {0, 0, 0}},   {0, {0, 0, 0}},         {0.5, {0.5, 0.25, 0}}, {1, {1, 0.5, 0}},
      {2, {1, 0.75, 1}}, {2.5, {1, 0.875, 1.5}}, {3, {1, 1, 2}},        {1e9, {1, 1, 2}}};
  for (const auto& [v, want] : cases) {
    const auto got = tf(v);
    for (int c = 0; c < 3; ++c)
      EXPECT_DOUBLE_EQ(got[c], want[c]) << "value " << v << " channel " << c;
  }
  // One point: constant; no points: zero; NaN stays NaN (the spectrum then refuses it).
  TransferFunction one;
  one.points = {{2, 0.1, 0.2, 0.3}};
  EXPECT_EQ(one(-1), (std::array<double, 3>{0.1, 0.2, 0.3}));
  EXPECT_EQ(one(7), (std::array<double, 3>{0.1, 0.2, 0.3}));
  EXPECT_EQ(TransferFunction{}(1), (std::array<double, 3>{0, 0, 0}));
  EXPECT_TRUE(std::isnan(tf(std::numeric_limits<double>::quiet_NaN())[0]));
}

TEST(Colour, ColormapEndpoints) {
  // Every map runs from its first colour at lo to its last at hi, exactly.
  const std::pair<const char*, std::pair<std::array<double, 3>, std::array<double, 3>>> ends[] = {
      {"gray", {{0, 0, 0}, {1, 1, 1}}},
      {"hot", {{0, 0, 0}, {1, 1, 1}}},
      {"bone", {{0, 0, 0}, {1, 1, 1}}},
      {"cool", {{0, 1, 1}, {1, 0, 1}}},
      {"viridis", {{0.267004, 0.004874, 0.329415}, {0.993248, 0.906157, 0.143936}}}};
  for (const auto& [name, want] : ends) {
    const TransferFunction tf = colormap(name, -10, 30);
    EXPECT_EQ(tf.points.front()[0], -10) << name;
    EXPECT_EQ(tf.points.back()[0], 30) << name;
    EXPECT_EQ(tf(-10), want.first) << name;
    EXPECT_EQ(tf(-1000), want.first) << name;
    EXPECT_EQ(tf(30), want.second) << name;
    EXPECT_EQ(tf(1000), want.second) << name;
  }
  EXPECT_EQ(colormap_names().size(), 5u);
  // Gray is linear; hot is pure red at its second control point.
  EXPECT_DOUBLE_EQ(colormap("gray", -10, 30)(0)[1], 0.25);
  const auto red = colormap("hot", 0, 1)(0.365079);
  EXPECT_DOUBLE_EQ(red[0], 1);
  EXPECT_DOUBLE_EQ(red[1], 0);
  // Unknown names list the known ones; an empty range is refused.
  try {
    colormap("jet", 0, 1);
    ADD_FAILURE() << "no error for jet";
  } catch (const UsageError& e) {
    const std::string m = e.what();
    for (const char* name : {"jet", "gray", "hot", "bone", "cool", "viridis"})
      EXPECT_NE(m.find(name), std::string::npos) << m;
  }
  EXPECT_THROW(colormap("hot", 1, 1), UsageError);
  EXPECT_THROW(colormap("hot", 0, std::numeric_limits<double>::infinity()), UsageError);
}

TEST(Colour, ChannelsAreScalarRenderingsOfTheChannelVolumes) {
  // Step 1: a band-limited volume and a transfer function with a kink inside its range.
  const VolumeGeometry grid{{36, 34, 40}, {1, 1.1, 0.9}, {-3, 2, 5}, {}};
  const Volume v = sample_blobs(random_blobs(grid, 4, 11, true), grid);
  const auto [lo, hi] = value_range(v);
  TransferFunction tf;
  tf.points = {{lo + 0.05 * (hi - lo), 0, 0.2, 0},
               {lo + 0.4 * (hi - lo), 1, 0, 0.5},
               {lo + 0.8 * (hi - lo), 2, 1, 0}};
  // Step 2: the library's channel volumes against the TF applied voxel by voxel here.
  const auto channels = apply_transfer_function(v, tf);
  std::array<Volume, 3> expected;
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(channels[c].size, v.size);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(channels[c].spacing[a], v.spacing[a]);
      EXPECT_EQ(channels[c].origin[a], v.origin[a]);
    }
    expected[c] = Volume(v.size, v.spacing, v.origin, v.direction);
  }
  double volume_err = 0;
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i) {
        const auto rgb = reference_tf(tf.points, v.at(i, j, k));
        for (int c = 0; c < 3; ++c) {
          expected[c].at(i, j, k) = static_cast<float>(rgb[c]);
          volume_err = std::max(volume_err, std::abs(double(channels[c].at(i, j, k)) - rgb[c]));
        }
      }
  EXPECT_LE(volume_err, 1e-6);
  // Step 3: each channel's rendering equals the scalar rendering of its own volume.
  for (const auto& req : cases::oblique_views()) {
    const View view = resolve_view(req, grid);
    std::array<Image, 3> images;
    for (int c = 0; c < 3; ++c) {
      images[c] = Spectrum(channels[c]).project(view);
      const Image truth = Spectrum(expected[c]).project(view);
      const double e = cases::relative_error(images[c], truth);
      EXPECT_LE(e, 1e-6) << "channel " << c;
      RecordProperty("channel_error_" + std::to_string(c), number(e));
      EXPECT_GT(max_abs(truth), 1.0) << "channel " << c << " is not blank";
    }
    // The channels differ from each other (the kink moves density between them).
    EXPECT_GT(cases::relative_error(images[0], images[1]), 0.1);
    EXPECT_GT(cases::relative_error(images[1], images[2]), 0.1);
  }
}
