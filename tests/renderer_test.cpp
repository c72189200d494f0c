// The pipeline's renderer on its own: scalar and colour, Fourier and raysum, one view and a
// batch, against the closed-form projections of band-limited blobs and exact voxel sums.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/raysum.h"
#include "fvr/renderer.h"

using namespace fvr;

namespace {

const VolumeGeometry kGrid{{36, 34, 40}, {1, 1.1, 0.9}, {-3, 2, 5}, {}};

std::vector<GaussianBlob> scaled(std::vector<GaussianBlob> blobs, double factor) {
  for (auto& b : blobs) b.amplitude *= factor;
  return blobs;
}

std::string number(double x) {
  std::ostringstream s;
  s << std::setprecision(3) << x;
  return s.str();
}

}  // namespace

TEST(Renderer, ScalarFourierMeetsTheClosedForm) {
  const auto blobs = random_blobs(kGrid, 4, 11, true);
  const Volume v = sample_blobs(blobs, kGrid);
  for (double tolerance : {0.0, 1e-5}) {
    RenderOptions o;
    o.spectrum.tolerance = tolerance;
    const Renderer r(v, o);
    EXPECT_EQ(r.channels(), 1u);
    ASSERT_NE(r.spectrum(), nullptr);
    for (const auto& req : cases::oblique_views()) {
      const View view = resolve_view(req, kGrid);
      const std::vector<Image> images = r.render(view);
      ASSERT_EQ(images.size(), 1u);
      const double e = cases::relative_error(images[0], blob_projection(blobs, view));
      // The default is within 1e-3 of the band-limited projection, a tolerance within 2x it
      EXPECT_LE(e, tolerance > 0 ? 2 * tolerance : 1e-3) << "tolerance " << tolerance;
      RecordProperty("error_" + number(tolerance), number(e));
    }
  }
}

TEST(Renderer, ColourChannelsMeetTheirClosedForms) {
  // Three channels: the same blobs at amplitudes 1, 2 and 0.5, each rendered on its own.
  const auto blobs = random_blobs(kGrid, 3, 5, true);
  const double factor[3] = {1, 2, 0.5};
  std::vector<Volume> channels;
  for (double f : factor) channels.push_back(sample_blobs(scaled(blobs, f), kGrid));
  const Renderer r(std::move(channels), RenderOptions{});
  EXPECT_EQ(r.channels(), 3u);
  EXPECT_EQ(r.geometry().size, kGrid.size);
  for (const auto& req : cases::oblique_views()) {
    const View view = resolve_view(req, kGrid);
    RenderReport report;
    const std::vector<Image> rgb = r.render(view, &report);
    ASSERT_EQ(rgb.size(), 3u);
    EXPECT_EQ(report.projections, 3u);
    for (int c = 0; c < 3; ++c)
      EXPECT_LE(cases::relative_error(rgb[c], blob_projection(scaled(blobs, factor[c]), view)),
                1e-3)
          << "channel " << c;
  }
}

TEST(Renderer, RaysumIsTheSpatialReferencePerChannel) {
  // A constant volume seen along an axis: value times the length of the box of voxel centres,
  // (n_y - 1) spacing (the trilinear interpolant is constant there), in every channel.
  const VolumeGeometry grid{{12, 10, 9}, {1, 1, 1}, {0, 0, 0}, {}};
  std::vector<Volume> channels;
  for (float value : {1.f, 2.f, 0.25f}) {
    Volume v(grid.size, grid.spacing);
    std::fill(v.data.begin(), v.data.end(), value);
    channels.push_back(std::move(v));
  }
  RenderOptions o;
  o.method = RenderMethod::raysum;
  o.threads = 2;
  const Renderer constant(channels, o);
  EXPECT_EQ(constant.spectrum(), nullptr);
  EXPECT_EQ(constant.describe(), "raysum");
  const View along_y = cases::axis_view(channels[0], 1);
  const std::vector<Image> rgb = constant.render(along_y);
  ASSERT_EQ(rgb.size(), 3u);
  const double value[3] = {1, 2, 0.25};
  for (int c = 0; c < 3; ++c)
    for (float p : rgb[c].pixels) ASSERT_NEAR(p, value[c] * 9, 1e-5 * value[c] * 9) << c;
  // Any volume, any view: the renderer's ray sum is the core's, serial, channel by channel
  const auto blobs = random_blobs(kGrid, 2, 4, true);
  const Volume v = sample_blobs(blobs, kGrid);
  const Renderer r(v, o);
  for (const auto& req : cases::oblique_views()) {
    const View view = resolve_view(req, kGrid);
    EXPECT_EQ(r.render(view)[0].pixels, raysum(v, view, 1).pixels);
  }
}

TEST(Renderer, BatchEqualsOneViewAtATime) {
  const auto blobs = random_blobs(kGrid, 2, 3, false);
  const Renderer r(sample_blobs(blobs, kGrid), RenderOptions{});
  const View base = resolve_view({}, kGrid);
  const std::vector<View> views = orbit_views(base, 4);
  ASSERT_EQ(views.size(), 4u);
  // An orbit turns about the up vector: a quarter turn is perpendicular, a half turn opposite
  EXPECT_NEAR(dot(views[1].direction, base.direction), 0, 1e-12);
  EXPECT_NEAR(dot(views[2].direction, base.direction), -1, 1e-12);
  for (const View& v : views) EXPECT_NEAR(dot(v.up, base.up), 1, 1e-12);
  EXPECT_EQ(orbit_views(base, 0).size(), 1u);
  std::vector<std::size_t> order;
  RenderReport report;
  r.render(
      views,
      [&](std::size_t i, std::vector<Image>&& images) {
        order.push_back(i);
        ASSERT_EQ(images.size(), 1u);
        EXPECT_EQ(images[0].pixels, r.render(views[i])[0].pixels) << i;
        EXPECT_LE(cases::relative_error(images[0], blob_projection(blobs, views[i])), 1e-3) << i;
      },
      &report);
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(report.projections, 4u);
  EXPECT_TRUE(report.tolerance_met);
}

TEST(Renderer, HighboostWithoutCutOffTakesTheVolumesDefault) {
  const Volume v = sample_blobs(random_blobs(kGrid, 2, 9, false), kGrid);
  RenderOptions o;
  o.project.filter = FrequencyFilter::parse("highboost:2", 0);
  const Renderer r(v, o);
  const View view = resolve_view({}, kGrid);
  ProjectOptions explicit_cut;
  explicit_cut.filter = FrequencyFilter::parse("highboost:2", 1 / (8 * 0.9));  // min spacing 0.9
  EXPECT_EQ(r.render(view)[0].pixels, r.spectrum()->project(view, explicit_cut).pixels);
  // ... and differs from no filter at all
  EXPECT_NE(r.render(view, ProjectOptions{})[0].pixels, r.render(view)[0].pixels);
}

TEST(Renderer, DescribesItsSettings) {
  const Volume v = sample_blobs(random_blobs(kGrid, 1, 2, false), kGrid);
  RenderOptions o;
  o.spectrum.kernel = KernelType::trilinear;
  o.spectrum.oversampling = 1.5;
  o.spectrum.precision = Precision::double_;
  const Renderer r(v, o);
  EXPECT_EQ(r.describe(), r.spectrum()->kernel().name() + ", pad 1.50, double");
  EXPECT_EQ(describe_settings(*r.spectrum()), r.describe());
  o.spectrum.transform = Transform::hartley;
  EXPECT_EQ(Renderer(v, o).describe(),
            r.spectrum()->kernel().name() + ", pad 1.50, double, hartley");
}

TEST(Renderer, RefusesChannelsItCannotRender) {
  const Volume v = sample_blobs(random_blobs(kGrid, 1, 2, false), kGrid);
  EXPECT_THROW(Renderer(std::vector<Volume>{v, v}, RenderOptions{}), UsageError);
  EXPECT_THROW(Renderer(std::vector<Volume>{}, RenderOptions{}), UsageError);
  const Volume other({36, 34, 41}, {1, 1.1, 0.9});
  EXPECT_THROW(Renderer(std::vector<Volume>{v, v, other}, RenderOptions{}), UsageError);
}
