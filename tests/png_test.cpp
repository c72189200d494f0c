// The in-memory PNG encoder: decoded with libpng's own reader, its samples are grey8's and
// grey16's levels (and the closed-form window mapping); write_image's PNG is the same bytes.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "fvr/error.h"
#include "fvr/image.h"
#include "fvr/io/image_output.h"
#include "fvr/io/sink.h"

namespace {

using fvr::Image;

struct Decoded {
  int width = 0, height = 0;
  std::vector<std::uint16_t> samples;  // row 0 first
};

// Decodes a grey PNG with libpng's simplified reader, at the file's own bit depth.
Decoded decode(const std::string& png, int bit_depth) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  EXPECT_TRUE(png_image_begin_read_from_memory(&image, png.data(), png.size())) << image.message;
  // Read 16-bit files as linear samples without a gamma change: the file's own values
  image.format = bit_depth == 8 ? PNG_FORMAT_GRAY : PNG_FORMAT_LINEAR_Y;
  image.flags &= ~PNG_IMAGE_FLAG_16BIT_sRGB;
  Decoded d;
  d.width = static_cast<int>(image.width);
  d.height = static_cast<int>(image.height);
  std::vector<std::uint8_t> buffer(PNG_IMAGE_SIZE(image));
  EXPECT_TRUE(png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr)) << image.message;
  png_image_free(&image);
  const std::size_t n = static_cast<std::size_t>(d.width) * d.height;
  d.samples.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    d.samples[i] =
        bit_depth == 8 ? buffer[i] : reinterpret_cast<const std::uint16_t*>(buffer.data())[i];
  return d;
}

// The IHDR's bit depth and whether the file carries a gAMA chunk.
struct Header {
  int bit_depth = 0, colour_type = -1;
  bool gama = false;
};
Header header(const std::string& png) {
  Header h;
  for (std::size_t off = 8; off + 8 <= png.size();) {
    const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(png[i]); };
    const std::size_t len = (std::size_t{byte(off)} << 24) | (byte(off + 1) << 16) |
                            (byte(off + 2) << 8) | byte(off + 3);
    const std::string type = png.substr(off + 4, 4);
    if (type == "IHDR") {
      h.bit_depth = byte(off + 16);
      h.colour_type = byte(off + 17);
    }
    if (type == "gAMA") h.gama = true;
    off += 12 + len;
  }
  return h;
}

Image random_image(int w, int h, unsigned seed) {
  Image img(w, h, 0.7);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.f, 13.f);
  for (float& p : img.pixels) p = u(rng);
  img.pixels[3] = std::nanf("");  // shown as the window's low end, like every writer
  return img;
}

TEST(Png, EightBitSamplesAreGrey8sLevels) {
  for (bool invert : {false, true}) {
    const Image img = random_image(37, 23, 5);
    const std::pair window{0.5, 9.25};
    const std::string png = fvr::io::encode_png(img, window, invert, 8);
    ASSERT_EQ(png.substr(0, 8), "\x89PNG\r\n\x1a\n");
    const Header h = header(png);
    EXPECT_EQ(h.bit_depth, 8);
    EXPECT_EQ(h.colour_type, 0);  // grey
    const Decoded d = decode(png, 8);
    ASSERT_EQ(d.width, 37);
    ASSERT_EQ(d.height, 23);
    const std::vector<std::uint8_t> grey = fvr::io::grey8(img, window, invert);
    ASSERT_EQ(d.samples.size(), grey.size());
    long differ = 0;
    for (std::size_t i = 0; i < grey.size(); ++i) differ += d.samples[i] != grey[i];
    EXPECT_EQ(differ, 0) << "invert " << invert;
  }
}

TEST(Png, LevelsFollowTheWindowInClosedForm) {
  // Row 0: 0..10, row 1: outside the window on both sides; window (0, 10)
  Image img(11, 2, 1.0);
  for (int i = 0; i < 11; ++i) {
    img.at(i, 0) = float(i);
    img.at(i, 1) = i % 2 ? 25.f : -7.f;
  }
  for (int bits : {8, 16})
    for (bool invert : {false, true}) {
      const Decoded d = decode(fvr::io::encode_png(img, {0.0, 10.0}, invert, bits), bits);
      const double full = bits == 8 ? 255 : 65535;
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 11; ++i) {
          const double v = std::clamp(img.at(i, j) / 10.0, 0.0, 1.0);
          EXPECT_EQ(d.samples[static_cast<std::size_t>(j * 11 + i)],
                    std::round((invert ? v : 1 - v) * full))
              << bits << " bit, invert " << invert << ", pixel " << i << "," << j;
        }
    }
}

TEST(Png, SixteenBitSamplesAreGrey16sLevelsWithNoLinearGamma) {
  const Image img = random_image(19, 31, 8);
  const std::pair window{-1.0, 11.0};
  const std::string png = fvr::io::encode_png(img, window, false, 16);
  const Header h = header(png);
  EXPECT_EQ(h.bit_depth, 16);
  EXPECT_EQ(h.colour_type, 0);
  EXPECT_FALSE(h.gama) << "16-bit samples marked with a gamma the 8-bit ones do not share";
  const Decoded d = decode(png, 16);
  ASSERT_EQ(d.width, 19);
  ASSERT_EQ(d.height, 31);
  const std::vector<std::uint16_t> grey = fvr::io::grey16(img, window, false);
  long differ = 0;
  for (std::size_t i = 0; i < grey.size(); ++i) differ += d.samples[i] != grey[i];
  EXPECT_EQ(differ, 0);
  // grey16 against grey8: the same mapping at another scale
  const std::vector<std::uint8_t> grey8 = fvr::io::grey8(img, window, false);
  for (std::size_t i = 0; i < grey.size(); ++i)
    EXPECT_NEAR(grey[i] / 65535.0, grey8[i] / 255.0, 0.5 / 255 + 1e-9) << i;
}

TEST(Png, WriteImageWritesTheEncodedBytes) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("fvr-png-test-" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(dir);
  const Image img = random_image(40, 30, 11);
  for (int bits : {8, 16}) {
    fvr::io::OutputOptions opt;
    opt.bit_depth = bits;
    opt.invert = bits == 16;
    const std::string path = (dir / (bits == 8 ? "x8.png" : "x16.png")).string();
    fvr::io::write_image(img, path, opt);
    std::ifstream in(path, std::ios::binary);
    const std::string file((std::istreambuf_iterator<char>(in)), {});
    EXPECT_EQ(file, fvr::io::encode_png(img, fvr::io::auto_window(img), opt.invert, bits)) << bits;
  }
  std::filesystem::remove_all(dir);
}

// A smooth image (what a projection looks like), on which zlib's effort shows.
Image smooth_image(int w, int h) {
  Image img(w, h, 1.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.pixels[static_cast<std::size_t>(y) * w + x] = static_cast<float>(std::exp(
          -((x - 0.4 * w) * (x - 0.4 * w) + (y - 0.6 * h) * (y - 0.6 * h)) / (0.05 * w * h)));
  return img;
}

TEST(Png, FastCompressionHoldsTheSameLevels) {
  for (const Image& img : {random_image(64, 48, 5), smooth_image(256, 200)})
    for (int bits : {8, 16}) {
      const auto window = fvr::io::auto_window(img);
      const std::string small = fvr::io::encode_png(img, window, false, bits);
      const std::string fast =
          fvr::io::encode_png(img, window, false, bits, fvr::io::PngCompression::fast);
      EXPECT_EQ(decode(fast, bits).samples, decode(small, bits).samples) << bits;
      EXPECT_NE(fast, small) << bits;  // another encoding of the same samples
    }
}

TEST(Png, AFrameSequenceSharesItsFirstFramesWindow) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("fvr-png-seq-" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(dir);
  const auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  const Image a = smooth_image(40, 30);
  Image b = a;
  for (float& p : b.pixels) p *= 2;  // the same picture, twice as dense
  for (bool per_frame : {false, true}) {
    fvr::io::OutputOptions opt;
    opt.window_per_frame = per_frame;
    const std::string pattern = (dir / (per_frame ? "p_%d.png" : "s_%d.png")).string();
    const fvr::io::ImageSink sink(pattern, opt, 2);
    sink.write(0, {a});
    sink.write(1, {b});
    const std::string second = read(sink.path(1));
    // Each frame's own window maps b to a's levels; the sequence's keeps a's window, so b is
    // darker (denser)
    const auto own = fvr::io::auto_window(b), first = fvr::io::auto_window(a);
    EXPECT_EQ(second, fvr::io::encode_png(b, per_frame ? own : first, false, 8)) << per_frame;
    EXPECT_EQ(decode(second, 8).samples == decode(read(sink.path(0)), 8).samples, per_frame);
  }
  std::filesystem::remove_all(dir);
}

TEST(Png, BadInputIsAUsageError) {
  const Image img = random_image(4, 4, 1);
  EXPECT_THROW(fvr::io::encode_png(img, {0, 1}, false, 12), fvr::UsageError);
  EXPECT_THROW(fvr::io::encode_png(img, {2, 2}, false, 8), fvr::UsageError);
  EXPECT_THROW(fvr::io::encode_png(img, {0, std::nan("")}, false, 16), fvr::UsageError);
  Image broken(4, 4, 1);
  broken.pixels.pop_back();
  EXPECT_THROW(fvr::io::encode_png(broken, {0, 1}, false, 8), fvr::UsageError);
  EXPECT_THROW(fvr::io::encode_png(Image(), {0, 1}, false, 8), fvr::UsageError);
}

}  // namespace
