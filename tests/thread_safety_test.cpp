// Spectrum::project is const and thread-safe: four threads rendering from one spectrum at once
// produce the images of the same views rendered one after another, bit for bit, in both
// precisions and both transforms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "fvr/phantom.h"
#include "fvr/spectrum.h"

using namespace fvr;

namespace {

constexpr int kBlobGrid = 40;

// Views of different directions, sizes and pixel spacings (so their slices have different
// periods and transform sizes, each planned on first use).
std::vector<View> test_views(const VolumeGeometry& grid) {
  struct Case {
    double azimuth, elevation, roll;
    int width, height;
    double pixel_spacing;
  };
  const Case cases[] = {{0, 0, 0, 48, 40, 1.0},      {30, 10, 0, 64, 64, 1.0},
                        {75, -20, 15, 40, 56, 1.3},  {120, 45, 0, 52, 52, 0.8},
                        {200, -60, 30, 36, 44, 1.1}, {300, 5, -40, 60, 48, 0.9}};
  std::vector<View> views;
  for (const Case& c : cases) {
    ViewRequest r;
    r.azimuth = c.azimuth;
    r.elevation = c.elevation;
    r.roll = c.roll;
    r.width = c.width;
    r.height = c.height;
    r.pixel_spacing = c.pixel_spacing;
    views.push_back(resolve_view(r, grid));
  }
  return views;
}

bool same_bits(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.pixels.size() == b.pixels.size() &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

// Max |image - truth| / max |truth|.
double relative_error(const Image& image, const Image& truth) {
  double diff = 0, peak = 0;
  for (std::size_t i = 0; i < truth.pixels.size(); ++i) {
    diff = std::max(diff, std::abs(double(image.pixels[i]) - truth.pixels[i]));
    peak = std::max(peak, std::abs(double(truth.pixels[i])));
  }
  return diff / peak;
}

void check_concurrent_equals_serial(Precision precision, Transform transform) {
  const Volume volume = blob_phantom(kBlobGrid);
  const auto blobs = blob_phantom_blobs(kBlobGrid);
  SpectrumOptions options;
  options.precision = precision;
  options.transform = transform;
  const Spectrum spectrum(volume, options);
  const std::vector<View> views = test_views(volume.geometry());
  const std::size_t V = views.size();

  // Four threads at once, each through every view in its own order, three times; the first
  // round plans every transform size concurrently
  constexpr int kThreads = 4, kRounds = 3;
  std::vector<std::vector<Image>> images(kThreads * kRounds, std::vector<Image>(V));
  std::vector<std::string> errors(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      try {
        for (int round = 0; round < kRounds; ++round)
          for (std::size_t k = 0; k < V; ++k) {
            const std::size_t v = (k * (t % 2 ? V - 1 : 1) + t + round) % V;
            images[t * kRounds + round][v] = spectrum.project(views[v]);
          }
      } catch (const std::exception& e) {
        errors[t] = e.what();
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(errors[t], "") << "thread " << t;

  // The same views one after another, on this thread, from the same spectrum
  for (std::size_t v = 0; v < V; ++v) {
    const Image serial = spectrum.project(views[v]);
    // Real images of the blobs (so equal images mean something)
    EXPECT_LE(relative_error(serial, blob_projection(blobs, views[v])), 2e-3) << "view " << v;
    int differing = 0;
    for (const auto& run : images)
      if (!same_bits(run[v], serial)) ++differing;
    EXPECT_EQ(differing, 0) << "view " << v << ": " << differing << " of " << images.size()
                            << " concurrent renderings differ from the serial one";
  }
}

}  // namespace

TEST(ThreadSafety, FourThreadsEqualSerialFourierFloat) {
  check_concurrent_equals_serial(Precision::single, Transform::fourier);
}

TEST(ThreadSafety, FourThreadsEqualSerialFourierDouble) {
  check_concurrent_equals_serial(Precision::double_, Transform::fourier);
}

TEST(ThreadSafety, FourThreadsEqualSerialHartleyFloat) {
  check_concurrent_equals_serial(Precision::single, Transform::hartley);
}

TEST(ThreadSafety, FourThreadsEqualSerialHartleyDouble) {
  check_concurrent_equals_serial(Precision::double_, Transform::hartley);
}
