// Tests of the tomography formats: MRC/CCP4 and multi-page TIFF volumes, view lists (JSON) and
// projection stacks, against files written by hand from their specifications.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fvr/error.h"
#include "fvr/image.h"
#include "fvr/io/stack.h"
#include "fvr/io/view_list.h"
#include "fvr/io/volume_io.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;
using fvr::Image;
using fvr::Vec3;
using fvr::View;
using fvr::Volume;

constexpr std::size_t kGiB = std::size_t{1} << 30;

using fvr::test_support::TempDir;

template <typename E = fvr::Error, typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception thrown";
  return "";
}

#define EXPECT_CONTAINS(text, key) \
  EXPECT_NE(std::string(text).find(key), std::string::npos) << "message: " << (text)

double relative(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

// ---------------------------------------------------------------------------------------------
// MRC files written from the MRC2014 specification: a 1024-byte header of 4-byte words, then
// the voxels, x fastest.

struct MrcHeader {
  std::int32_t n[3] = {0, 0, 0};
  std::int32_t mode = 2;
  std::int32_t m[3] = {0, 0, 0};  // sampling along the cell
  float cell[3] = {0, 0, 0};      // cell lengths, angstroms
  std::int32_t map[3] = {1, 2, 3};
  float origin[3] = {0, 0, 0};
};

std::string mrc_bytes(const MrcHeader& h, const std::vector<float>& voxels) {
  std::string bytes(1024, '\0');
  const auto put = [&](int word, const void* value) { std::memcpy(&bytes[4 * word], value, 4); };
  for (int a = 0; a < 3; ++a) {
    put(a, &h.n[a]);          // NX NY NZ
    put(7 + a, &h.m[a]);      // MX MY MZ
    put(10 + a, &h.cell[a]);  // X_LENGTH ...
    const float angle = 90;
    put(13 + a, &angle);        // ALPHA BETA GAMMA
    put(16 + a, &h.map[a]);     // MAPC MAPR MAPS
    put(49 + a, &h.origin[a]);  // ORIGIN
  }
  put(3, &h.mode);
  const auto [lo, hi] = std::minmax_element(voxels.begin(), voxels.end());
  put(19, &*lo);
  put(20, &*hi);
  std::memcpy(&bytes[208], "MAP ", 4);
  bytes[212] = 0x44;  // MACHST: little-endian
  bytes[213] = 0x44;
  bytes.append(reinterpret_cast<const char*>(voxels.data()), voxels.size() * sizeof(float));
  return bytes;
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

std::vector<float> ramp(std::size_t n) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = 0.5f * static_cast<float>(i) - 3.f;
  return v;
}

TEST(Mrc, HandWrittenFileGivesCellOverSamplingAsVoxelSize) {
  TempDir tmp;
  MrcHeader h;
  h.n[0] = 4, h.n[1] = 3, h.n[2] = 2;
  // Sampling along the cell differs from the stored counts on x: the voxel size is cell / M.
  h.m[0] = 8, h.m[1] = 3, h.m[2] = 2;
  h.cell[0] = 10.6f, h.cell[1] = 3.9f, h.cell[2] = 1.5f;
  h.origin[0] = -12.5f, h.origin[1] = 3.25f, h.origin[2] = 0.5f;
  const std::vector<float> voxels = ramp(24);
  for (const char* ext : {".mrc", ".map", ".rec", ".mrcs"}) {
    const std::string path = tmp.file(std::string("hand") + ext);
    write_file(path, mrc_bytes(h, voxels));
    const fvr::io::VolumeInfo info = fvr::io::read_volume_info(path);
    EXPECT_EQ(info.format, "MRC") << ext;
    EXPECT_EQ(info.component_type, "float32") << ext;
    const Volume v = fvr::io::read_volume(path, kGiB);
    ASSERT_EQ(v.size, (std::array<std::int64_t, 3>{4, 3, 2})) << ext;
    for (int a = 0; a < 3; ++a) {
      // The voxel size in double from the stored float cell length.
      EXPECT_EQ(v.spacing[a], static_cast<double>(h.cell[a]) / h.m[a]) << ext << " axis " << a;
      EXPECT_EQ(v.origin[a], static_cast<double>(h.origin[a])) << ext << " axis " << a;
    }
    EXPECT_EQ(v.data, voxels) << ext;
  }
}

TEST(Mrc, PermutedAxesAndTruncatedFilesAreRefused) {
  TempDir tmp;
  MrcHeader h;
  h.n[0] = h.m[0] = 4, h.n[1] = h.m[1] = 3, h.n[2] = h.m[2] = 2;
  h.cell[0] = h.cell[1] = h.cell[2] = 4;
  h.map[0] = 3, h.map[2] = 1;
  write_file(tmp.file("permuted.mrc"), mrc_bytes(h, ramp(24)));
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(tmp.file("permuted.mrc"), kGiB); }),
                  "axis order");
  h.map[0] = 1, h.map[2] = 3;
  std::string bytes = mrc_bytes(h, ramp(24));
  bytes.resize(bytes.size() - 8);
  write_file(tmp.file("short.mrc"), bytes);
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(tmp.file("short.mrc"), kGiB); }),
                  "truncated");
}

// ---------------------------------------------------------------------------------------------
// Round trips of volumes through MRC and TIFF: the geometry each format holds, the voxels.

Volume test_volume(fvr::Vec3 spacing, fvr::Vec3 origin) {
  Volume v({6, 5, 3}, spacing, origin);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  for (float& x : v.data) x = u(rng);
  return v;
}

TEST(VolumeFormats, MrcKeepsSpacingOriginAndVoxels) {
  TempDir tmp;
  const Volume v = test_volume({0.7, 1.3, 2.1}, {-4.5, 2.25, 8});
  for (const char* ext : {".mrc", ".map", ".rec", ".mrcs"}) {
    const std::string path = tmp.file(std::string("v") + ext);
    fvr::io::write_volume(v, path);
    const Volume r = fvr::io::read_volume(path, kGiB);
    EXPECT_EQ(r.size, v.size) << ext;
    for (int a = 0; a < 3; ++a) {
      EXPECT_LT(relative(r.spacing[a], v.spacing[a]), 1e-6) << ext << " axis " << a;
      EXPECT_EQ(r.origin[a], v.origin[a]) << ext << " axis " << a;
    }
    EXPECT_EQ(r.data, v.data) << ext;
  }
}

TEST(VolumeFormats, TiffKeepsPixelSpacingAndVoxels) {
  TempDir tmp;
  const Volume v = test_volume({0.35, 0.35, 1}, {0, 0, 0});
  for (const char* ext : {".tif", ".tiff"}) {
    const std::string path = tmp.file(std::string("v") + ext);
    fvr::io::write_volume(v, path);
    EXPECT_EQ(fvr::io::read_volume_info(path).format, "TIFF");
    const Volume r = fvr::io::read_volume(path, kGiB);
    EXPECT_EQ(r.size, v.size) << ext;
    for (int a = 0; a < 3; ++a) EXPECT_LT(relative(r.spacing[a], v.spacing[a]), 1e-6) << ext;
    EXPECT_EQ(r.data, v.data) << ext;
  }
}

TEST(VolumeFormats, GeometryAFormatCannotHoldIsRefusedAndNothingWritten) {
  TempDir tmp;
  Volume rotated = test_volume({1, 1, 1}, {0, 0, 0});
  rotated.direction.m[0][0] = rotated.direction.m[1][1] = 0;
  rotated.direction.m[0][1] = 1, rotated.direction.m[1][0] = -1;
  EXPECT_CONTAINS(
      error_of<fvr::UsageError>([&] { fvr::io::write_volume(rotated, tmp.file("r.mrc")); }),
      "orientation");
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] {
                    fvr::io::write_volume(test_volume({1, 1, 2}, {0, 0, 0}), tmp.file("z.tif"));
                  }),
                  "slice spacing");
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] {
                    fvr::io::write_volume(test_volume({1, 1, 1}, {1, 0, 0}), tmp.file("o.tif"));
                  }),
                  "origin");
  EXPECT_EQ(tmp.count(), 0u);
}

// A 3-page float TIFF written with libtiff itself, 0.5 mm pixels (50.8 pixels per inch).
void write_tiff_pages(const std::string& path, int w, int h, const std::vector<float>& voxels) {
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(tif, nullptr);
  const int pages = static_cast<int>(voxels.size()) / (w * h);
  for (int p = 0; p < pages; ++p) {
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, w);
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, h);
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 32);
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, h);
    TIFFSetField(tif, TIFFTAG_RESOLUTIONUNIT, RESUNIT_INCH);
    TIFFSetField(tif, TIFFTAG_XRESOLUTION, 50.8f);
    TIFFSetField(tif, TIFFTAG_YRESOLUTION, 50.8f);
    TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
    TIFFSetField(tif, TIFFTAG_PAGENUMBER, p, pages);
    for (int row = 0; row < h; ++row) {
      std::vector<float> line(voxels.begin() + (p * h + row) * w,
                              voxels.begin() + (p * h + row + 1) * w);
      ASSERT_EQ(TIFFWriteScanline(tif, line.data(), static_cast<std::uint32_t>(row), 0), 1);
    }
    ASSERT_EQ(TIFFWriteDirectory(tif), 1);
  }
  TIFFClose(tif);
}

TEST(VolumeFormats, ThreePageTiffReadsAsAVolumeAndAStack) {
  TempDir tmp;
  const std::string path = tmp.file("pages.tif");
  const std::vector<float> voxels = ramp(5 * 4 * 3);
  write_tiff_pages(path, 5, 4, voxels);
  const Volume v = fvr::io::read_volume(path, kGiB);
  ASSERT_EQ(v.size, (std::array<std::int64_t, 3>{5, 4, 3}));
  EXPECT_EQ(v.data, voxels);
  EXPECT_NEAR(v.spacing.x, 0.5, 1e-6);
  EXPECT_NEAR(v.spacing.y, 0.5, 1e-6);
  EXPECT_EQ(v.spacing.z, 1.0);
  const std::vector<Image> stack = fvr::io::read_stack(path, kGiB);
  ASSERT_EQ(stack.size(), 3u);
  for (int p = 0; p < 3; ++p) {
    EXPECT_NEAR(stack[p].pixel_spacing, 0.5, 1e-6);
    // Row 0 of the page is row 0 of the image (the top).
    EXPECT_EQ(stack[p].at(0, 0), voxels[p * 20]);
    EXPECT_EQ(stack[p].at(4, 3), voxels[p * 20 + 19]);
  }
}

// ---------------------------------------------------------------------------------------------
// View lists.

std::string list_json(const std::string& views, const std::string& head = "") {
  return "{" + (head.empty() ? std::string("\"pixel_spacing\": 0.5, \"size\": [8, 6], ") : head) +
         "\"views\": [" + views + "]}";
}

constexpr const char* kGoodView = R"({"view_dir": [0, 1, 0], "up": [0, 0, 1]})";

TEST(ViewList, ReadingNamesTheFaultAndTheView) {
  const std::string good = kGoodView;
  const std::pair<std::string, std::string> cases[] = {
      {"not json", "not valid JSON"},
      {"[1, 2]", "expected an object"},
      {R"({"size": [8, 6], "views": [)" + good + "]}", "no \"pixel_spacing\""},
      {list_json(good, R"("pixel_spacing": "a", "size": [8, 6], )"), "not a number"},
      {list_json(good, R"("pixel_spacing": -1, "size": [8, 6], )"), "must be positive"},
      {list_json(good, R"("pixel_spacing": 0, "size": [8, 6], )"), "must be positive"},
      {list_json(good, R"("pixel_spacing": 1, "size": [0, 6], )"), "at least 1x1"},
      {list_json(good, R"("pixel_spacing": 1, "size": [8.5, 6], )"), "not a whole number"},
      {list_json(good, R"("pixel_spacing": 1, "size": [8], )"), "expected [W, H]"},
      {list_json(""), "non-empty"},
      {list_json(good + R"(, {"view_dir": [1, 0, 0]})"), "view 1: no \"up\""},
      {list_json(R"({"up": [0, 0, 1]})"), "view 0: no \"view_dir\""},
      {list_json(R"({"view_dir": [0, 0, 0], "up": [0, 0, 1]})"), "view 0: the view direction is"},
      {list_json(good + "," + good + R"(, {"view_dir": [0, 0, 2], "up": [0, 0, -1]})"),
       "view 2: the up vector is parallel"},
      {list_json(R"({"view_dir": ["x", 1, 0], "up": [0, 0, 1]})"), "view 0: view_dir is \"x\""},
      {list_json(R"({"view_dir": [0, 1], "up": [0, 0, 1]})"), "expected three numbers"},
      {list_json(R"({"view_dir": [0, 1, 0], "up": [0, 0, 1], "center": [1, 2]})"),
       "view 0: center"},
      {list_json("3"), "view 0 is 3"},
  };
  for (const auto& [text, key] : cases) {
    const std::string message = error_of([&] { fvr::io::parse_view_list(text, "'views.json'"); });
    EXPECT_CONTAINS(message, key) << "for " << text;
    EXPECT_CONTAINS(message, "'views.json'") << "for " << text;
  }
}

std::vector<View> random_unit_views(int n) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  fvr::VolumeGeometry grid;
  grid.size = {20, 30, 40};
  std::vector<View> views;
  for (int i = 0; i < n; ++i) {
    fvr::ViewRequest r;
    r.direction = {g(rng), g(rng), g(rng)};
    r.up = {g(rng), g(rng), g(rng)};
    r.center = Vec3{g(rng), g(rng), g(rng)};
    r.width = 17;
    r.height = 9;
    r.pixel_spacing = 0.1 + 1.0 / 3;
    views.push_back(fvr::resolve_view(r, grid));
  }
  return views;
}

TEST(ViewList, WrittenInFullPrecisionAndReadBackToTheSameViews) {
  TempDir tmp;
  const std::vector<View> views = random_unit_views(6);
  const std::string path = tmp.file("views.json");
  fvr::io::write_view_list(views, path);
  const fvr::io::ViewList list = fvr::io::read_view_list(path);
  EXPECT_EQ(list.width, 17);
  EXPECT_EQ(list.height, 9);
  EXPECT_EQ(list.pixel_spacing, 0.1 + 1.0 / 3);
  ASSERT_EQ(list.views.size(), views.size());
  fvr::VolumeGeometry other;
  other.size = {3, 3, 3};
  const std::vector<View> back = fvr::io::resolve_views(list, other);
  for (std::size_t i = 0; i < views.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      // The numbers read back exactly; resolving again moves a unit vector by rounding only.
      EXPECT_EQ(list.views[i].direction[a], views[i].direction[a]);
      EXPECT_EQ(list.views[i].up[a], views[i].up[a]);
      EXPECT_EQ(back[i].center[a], views[i].center[a]);
      EXPECT_NEAR(back[i].direction[a], views[i].direction[a], 1e-15);
      EXPECT_NEAR(back[i].up[a], views[i].up[a], 1e-15);
      EXPECT_NEAR(back[i].right[a], views[i].right[a], 1e-15);
    }
    EXPECT_EQ(back[i].width, 17);
    EXPECT_EQ(back[i].height, 9);
  }
}

TEST(ViewList, ViewsAreResolvedAsResolveViewDoesAndAMissingCentreIsTheVolumes) {
  const fvr::io::ViewList list =
      fvr::io::parse_view_list(list_json(R"({"view_dir": [3, 4, 0], "up": [0, 1, 1]})"));
  Volume grid({10, 20, 30}, {1, 2, 0.5}, {5, -5, 1});
  const View v = fvr::io::resolve_views(list, grid)[0];
  // Closed form: d = (0.6, 0.8, 0); up' = normalised (0,1,1) - 0.8 d; right = d x up'.
  const Vec3 d{0.6, 0.8, 0};
  const Vec3 u0 = Vec3{0, 1, 1} - 0.8 * d;
  const Vec3 up = (1 / fvr::norm(u0)) * u0;
  const Vec3 right = fvr::cross(d, up);
  const Vec3 centre{5 + 4.5 * 1, -5 + 9.5 * 2, 1 + 14.5 * 0.5};
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(v.direction[a], d[a], 1e-15);
    EXPECT_NEAR(v.up[a], up[a], 1e-15);
    EXPECT_NEAR(v.right[a], right[a], 1e-15);
    EXPECT_NEAR(v.center[a], centre[a], 1e-12);
  }
  EXPECT_EQ(v.width, 8);
  EXPECT_EQ(v.height, 6);
  EXPECT_EQ(v.pixel_spacing, 0.5);
}

TEST(ViewList, WritingViewsOfDifferentSizesIsRefused) {
  TempDir tmp;
  std::vector<View> views = random_unit_views(2);
  views[1].width = 3;
  EXPECT_CONTAINS(
      error_of<fvr::UsageError>([&] { fvr::io::write_view_list(views, tmp.file("v.json")); }),
      "view 1");
  EXPECT_EQ(tmp.count(), 0u);
}

// ---------------------------------------------------------------------------------------------
// Stacks.

std::vector<Image> test_images(int n, int w, int h, double ps) {
  std::vector<Image> images;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-10.f, 10.f);
  for (int i = 0; i < n; ++i) {
    Image img(w, h, ps);
    for (float& p : img.pixels) p = u(rng);
    images.push_back(img);
  }
  return images;
}

class StackRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(StackRoundTrip, PixelsAndSpacing) {
  TempDir tmp;
  const std::string path = tmp.file(std::string("stack") + GetParam());
  const std::vector<Image> images = test_images(4, 7, 5, 0.6);
  fvr::io::write_stack(images, path);
  const fvr::io::StackInfo info = fvr::io::read_stack_info(path);
  EXPECT_EQ(info.width, 7);
  EXPECT_EQ(info.height, 5);
  EXPECT_EQ(info.views, 4);
  // Stored as W x H x V with spacing (ps, ps, 1): x = column, y = row from the top, z = view.
  const Volume v = fvr::io::read_volume(path, kGiB);
  EXPECT_EQ(v.size, (std::array<std::int64_t, 3>{7, 5, 4}));
  EXPECT_LT(relative(v.spacing.x, 0.6), 1e-6);
  EXPECT_LT(relative(v.spacing.y, 0.6), 1e-6);
  EXPECT_LT(relative(v.spacing.z, 1.0), 1e-6);
  EXPECT_EQ(v.at(3, 2, 1), images[1].at(3, 2));
  const std::vector<Image> back = fvr::io::read_stack(path, kGiB);
  ASSERT_EQ(back.size(), images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(back[i].width, 7);
    EXPECT_EQ(back[i].height, 5);
    EXPECT_LT(relative(back[i].pixel_spacing, 0.6), 1e-6);
    EXPECT_EQ(back[i].pixels, images[i].pixels) << "view " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, StackRoundTrip,
                         ::testing::Values(".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz",
                                           ".mrc", ".mrcs", ".tif"),
                         [](const auto& info) {
                           std::string name = info.param + 1;
                           std::replace(name.begin(), name.end(), '.', '_');
                           return name;
                         });

TEST(Stack, NonFinitePixelsAreCountedAndNothingIsWritten) {
  TempDir tmp;
  std::vector<Image> images = test_images(3, 4, 4, 1);
  images[0].at(1, 1) = std::numeric_limits<float>::quiet_NaN();
  images[2].at(3, 0) = std::numeric_limits<float>::infinity();
  EXPECT_CONTAINS(error_of([&] { fvr::io::write_stack(images, tmp.file("s.nrrd")); }),
                  "2 NaN or infinite pixels");
  EXPECT_EQ(tmp.count(), 0u);
  // And a file holding them is refused on reading, with the count.
  Volume v({4, 4, 2}, {1, 1, 1});
  v.data[5] = std::numeric_limits<float>::quiet_NaN();
  fvr::io::write_volume(v, tmp.file("nan.nrrd"));
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_stack(tmp.file("nan.nrrd"), kGiB); }),
                  "1 NaN or infinite pixels");
}

// A render's --stack: the images set as they arrive, in any order, then written once.
TEST(Stack, BufferFilledOutOfOrderIsWrittenInViewOrder) {
  TempDir tmp;
  const std::vector<Image> images = test_images(5, 6, 3, 0.8);
  fvr::io::StackBuffer stack(6, 3, 0.8, images.size());
  for (std::size_t i : {3u, 0u, 4u, 1u}) stack.set(i, images[i]);
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] { stack.write(tmp.file("s.nrrd")); }),
                  "1 of 5 stack images were not set");
  EXPECT_EQ(tmp.count(), 0u);
  stack.set(2, images[0]);
  stack.set(2, images[2]);  // set again: the last image counts
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] { stack.set(5, images[0]); }), "image 5");
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] { stack.set(1, Image(6, 3, 0.9)); }), "image 1");
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] { stack.set(1, Image(3, 6, 0.8)); }), "image 1");
  Image nan = images[1];
  nan.at(2, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_CONTAINS(error_of([&] { stack.set(1, nan); }), "1 NaN or infinite pixels");
  stack.write(tmp.file("s.nrrd"));
  const std::vector<Image> back = fvr::io::read_stack(tmp.file("s.nrrd"), kGiB);
  ASSERT_EQ(back.size(), images.size());
  for (std::size_t i = 0; i < images.size(); ++i)
    EXPECT_EQ(back[i].pixels, images[i].pixels) << "view " << i;
  EXPECT_CONTAINS(error_of<fvr::UsageError>([] { fvr::io::StackBuffer(0, 3, 1, 2); }), "pixel");
  EXPECT_CONTAINS(error_of<fvr::UsageError>([] { fvr::io::StackBuffer(2, 3, 1, 0); }), "0 views");
  EXPECT_CONTAINS(error_of([] { fvr::io::StackBuffer(100000, 100000, 1, 100000); }), "memory");
}

TEST(Stack, BadStacksAreRefusedBeforeWritingOrAllocating) {
  TempDir tmp;
  std::vector<Image> images = test_images(2, 4, 4, 1);
  images[1] = Image(4, 5, 1);
  EXPECT_CONTAINS(
      error_of<fvr::UsageError>([&] { fvr::io::write_stack(images, tmp.file("s.nrrd")); }),
      "image 1");
  EXPECT_CONTAINS(error_of<fvr::UsageError>(
                      [&] { fvr::io::write_stack(test_images(2, 4, 4, 1), tmp.file("s.png")); }),
                  "unsupported extension");
  EXPECT_CONTAINS(error_of<fvr::UsageError>([&] { fvr::io::write_stack({}, tmp.file("s.nrrd")); }),
                  "one image");
  EXPECT_EQ(tmp.count(), 0u);
  fvr::io::write_stack(test_images(3, 40, 30, 1), tmp.file("big.nrrd"));
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_stack(tmp.file("big.nrrd"), 1000); }), "needs");
  Volume rect({4, 4, 2}, {1, 2, 1});
  fvr::io::write_volume(rect, tmp.file("rect.nrrd"));
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_stack(tmp.file("rect.nrrd"), kGiB); }),
                  "square pixels");
}

}  // namespace
