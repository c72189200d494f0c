// Tests of the ITK-based IO layer: volume formats, real data, error messages, image output.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "fvr/error.h"
#include "fvr/geometry.h"
#include "fvr/image.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "fvr/io/volume_io.h"
#include "fvr/volume.h"
#include "temp_dir.h"

#ifndef FVR_SHARED_DATA
#define FVR_SHARED_DATA "../shared/data"
#endif

namespace {

namespace fs = std::filesystem;
using fvr::Image;
using fvr::Mat3;
using fvr::Vec3;
using fvr::Volume;
using fvr::io::OutputOptions;

constexpr std::size_t kGiB = std::size_t{1} << 30;

using fvr::test_support::TempDir;

// The message of the fvr::Error that f throws ("" and a failure if it throws none).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const fvr::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no fvr::Error thrown";
  return "";
}

#define EXPECT_CONTAINS(text, key) \
  EXPECT_NE(std::string(text).find(key), std::string::npos) << "message: " << (text)

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A NRRD header written by hand, followed by `data_bytes` zero bytes of attached raw data.
void write_nrrd(const std::string& path, const std::string& fields, std::size_t data_bytes) {
  write_bytes(path, "NRRD0004\n" + fields + "encoding: raw\nendian: little\n\n" +
                        std::string(data_bytes, '\0'));
}

// Anisotropic, off-origin, rotated, random-valued.
Volume random_volume(std::array<std::int64_t, 3> n) {
  Mat3 d;
  const Vec3 axis{1, 2, 3};
  for (int c = 0; c < 3; ++c) {
    Vec3 e;
    e[c] = 1;
    const Vec3 col = fvr::rotate(e, axis, 30);
    for (int r = 0; r < 3; ++r) d.m[r][c] = col[r];
  }
  Volume v(n, {0.8, 1.25, 2.5}, {-31.7, 12.4, 5.05}, d);
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-1000.f, 1000.f);
  for (float& x : v.data) x = u(rng);
  return v;
}

void expect_same_grid(const Volume& a, const Volume& b, bool direction) {
  EXPECT_EQ(a.size, b.size);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.spacing[i], b.spacing[i], 1e-5) << "axis " << i;
    EXPECT_NEAR(a.origin[i], b.origin[i], 1e-5) << "axis " << i;
    for (int j = 0; direction && j < 3; ++j)
      EXPECT_NEAR(a.direction.m[i][j], b.direction.m[i][j], 1e-5) << i << "," << j;
  }
}

// ---------------------------------------------------------------------------------------------
// Round trips through every volume format.

class VolumeRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(VolumeRoundTrip, GeometryAndVoxels) {
  TempDir tmp;
  const std::string ext = GetParam();
  const std::string path = tmp.file("vol" + ext);
  const Volume v = random_volume({7, 5, 4});
  const std::vector<float> voxels = v.data;
  fvr::io::write_volume(v, path);
  EXPECT_EQ(v.data, voxels) << "written from the volume's own voxels, which must stay as they were";
  const Volume r = fvr::io::read_volume(path, kGiB);
  // Legacy VTK (STRUCTURED_POINTS) has no direction: ITK writes size, spacing and origin only
  // and reads identity. NIfTI keeps direction as a float quaternion, origin and spacing as
  // float: all round-trip to ~1e-6, inside the tolerance.
  const bool has_direction = ext != ".vtk";
  expect_same_grid(v, r, has_direction);
  if (!has_direction) {
    EXPECT_EQ(r.direction.m, Mat3::identity().m);
  }
  EXPECT_EQ(r.data, v.data);
  // Nothing left besides the file itself (and the data file of a detached header).
  const auto names = tmp.entries();
  if (ext == std::string(".nhdr") || ext == std::string(".mhd")) {
    EXPECT_EQ(names, (std::vector<std::string>{"vol" + ext, "vol.raw"}));
    EXPECT_EQ(read_bytes(path).find(tmp.path().string()), std::string::npos)
        << "header refers to the data file by absolute path";
  } else {
    EXPECT_EQ(names, std::vector<std::string>{"vol" + ext});
  }
  const auto info = fvr::io::read_volume_info(path);
  EXPECT_EQ(info.dimensions, 3);
  EXPECT_EQ(info.components, 1);
  EXPECT_EQ(info.component_type, "float32");
  EXPECT_EQ(info.size, v.size);
  for (int a = 0; a < 3; ++a) {  // the header agrees with what was read
    EXPECT_DOUBLE_EQ(info.spacing[a], r.spacing[a]);
    EXPECT_DOUBLE_EQ(info.origin[a], r.origin[a]);
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(info.direction.m[a][c], r.direction.m[a][c]);
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, VolumeRoundTrip,
                         ::testing::Values(".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz",
                                           ".vtk"),
                         [](const auto& p) {
                           std::string s = p.param + 1;
                           std::replace(s.begin(), s.end(), '.', '_');
                           return s;
                         });

TEST(VolumeIo, InfoFormatNames) {
  TempDir tmp;
  const Volume v = random_volume({3, 3, 3});
  const std::pair<const char*, const char*> cases[] = {
      {"a.nrrd", "NRRD"}, {"a.mha", "MetaImage"}, {"a.nii.gz", "NIfTI"}, {"a.vtk", "VTK"}};
  for (const auto& [name, format] : cases) {
    fvr::io::write_volume(v, tmp.file(name));
    EXPECT_EQ(fvr::io::read_volume_info(tmp.file(name)).format, format) << name;
  }
}

TEST(VolumeIo, WriteOverwritesExisting) {
  TempDir tmp;
  Volume v = random_volume({4, 4, 4});
  fvr::io::write_volume(v, tmp.file("v.nrrd"));
  v.data[0] = 123.f;
  fvr::io::write_volume(v, tmp.file("v.nrrd"));
  EXPECT_EQ(fvr::io::read_volume(tmp.file("v.nrrd"), kGiB).data[0], 123.f);
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"v.nrrd"});
}

// ---------------------------------------------------------------------------------------------
// Real volumes from the shared data folder.

std::string data_path(const std::string& rel) {
  return std::string(FVR_SHARED_DATA) + "/" + rel;
}

#define REQUIRE_SHARED_DATA()             \
  if (!fs::is_directory(FVR_SHARED_DATA)) \
  GTEST_SKIP() << "shared data folder not found: " << FVR_SHARED_DATA

void expect_grid(const Volume& v, std::array<std::int64_t, 3> n, Vec3 spacing, double tol) {
  EXPECT_EQ(v.size, n);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.spacing[a], spacing[a], tol) << "axis " << a;
  EXPECT_EQ(v.data.size(), static_cast<std::size_t>(n[0] * n[1] * n[2]));
}

TEST(SharedData, HeadsqNrrdDataFileList) {
  REQUIRE_SHARED_DATA();
  const Volume v = fvr::io::read_volume(data_path("headsq/headsq.nhdr"), kGiB);
  expect_grid(v, {64, 64, 93}, {3.2, 3.2, 1.5}, 1e-9);
  // Slice k is the little-endian uint16 file quarter.(k+1).
  for (int k : {0, 46, 92}) {
    const std::string raw = read_bytes(data_path("headsq/quarter." + std::to_string(k + 1)));
    ASSERT_EQ(raw.size(), 64u * 64u * 2u);
    for (int n = 0; n < 64 * 64; ++n) {
      const auto lo = static_cast<unsigned char>(raw[2 * n]);
      const auto hi = static_cast<unsigned char>(raw[2 * n + 1]);
      ASSERT_EQ(v.at(n % 64, n / 64, k), float(lo | hi << 8)) << "slice " << k << " voxel " << n;
    }
  }
  EXPECT_EQ(fvr::io::read_volume_info(data_path("headsq/headsq.nhdr")).component_type, "uint16");
}

TEST(SharedData, ToothBigEndian) {
  REQUIRE_SHARED_DATA();
  const Volume v = fvr::io::read_volume(data_path("tooth/tooth.nhdr"), kGiB);
  expect_grid(v, {103, 94, 161}, {1, 1, 1}, 1e-9);
  const std::string raw = read_bytes(data_path("tooth/tooth.raw"));
  ASSERT_EQ(raw.size(), v.data.size() * 2);
  for (std::size_t n = 0; n < v.data.size(); ++n) {
    const auto hi = static_cast<unsigned char>(raw[2 * n]);
    const auto lo = static_cast<unsigned char>(raw[2 * n + 1]);
    ASSERT_EQ(v.data[n], float(hi << 8 | lo)) << "voxel " << n;
  }
}

TEST(SharedData, IronProtVtk) {
  REQUIRE_SHARED_DATA();
  const Volume v = fvr::io::read_volume(data_path("ironProt.vtk"), kGiB);
  expect_grid(v, {68, 68, 68}, {1, 1, 1}, 1e-9);
  const std::string raw = read_bytes(data_path("ironProt.vtk"));
  // uint8 voxels after the header line "LOOKUP_TABLE default\n".
  const std::size_t start = raw.find("LOOKUP_TABLE default\n") + 21;
  ASSERT_GE(raw.size(), start + v.data.size());
  for (std::size_t n = 0; n < v.data.size(); ++n)
    ASSERT_EQ(v.data[n], float(static_cast<unsigned char>(raw[start + n]))) << "voxel " << n;
}

TEST(SharedData, HeadMrMetaImage) {
  REQUIRE_SHARED_DATA();
  const Volume v = fvr::io::read_volume(data_path("headmr/HeadMRVolume.mhd"), kGiB);
  expect_grid(v, {48, 62, 42}, {4, 4, 4}, 1e-9);
  const std::string raw = read_bytes(data_path("headmr/HeadMRVolume.raw"));
  ASSERT_EQ(raw.size(), v.data.size());
  for (std::size_t n = 0; n < v.data.size(); ++n)
    ASSERT_EQ(v.data[n], float(static_cast<unsigned char>(raw[n]))) << "voxel " << n;
  EXPECT_EQ(fvr::io::read_volume_info(data_path("headmr/HeadMRVolume.mhd")).component_type,
            "uint8");
}

TEST(SharedData, NiftiVolumes) {
  REQUIRE_SHARED_DATA();
  struct Case {
    const char* file;
    std::array<std::int64_t, 3> size;
    Vec3 spacing;
    double max_value;  // raw maximum times scl_slope
  };
  const Case cases[] = {
      {"seg3D_MR.nii.gz", {160, 232, 160}, {1, 0.898437, 0.898437}, 255 * 2.007843},
      {"stroke_T1.nii.gz", {124, 160, 140}, {1, 1, 1}, 252},
      {"ch2.nii.gz", {181, 217, 181}, {1, 1, 1}, 254}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const Volume v = fvr::io::read_volume(data_path(c.file), kGiB);
    expect_grid(v, c.size, c.spacing, 1e-5);
    // seg3D_MR stores uint8 with scl_slope 2.0078: ITK applies it.
    EXPECT_NEAR(fvr::value_range(v).second, c.max_value, 1e-3);
    EXPECT_EQ(fvr::value_range(v).first, 0.f);
    EXPECT_EQ(fvr::io::read_volume_info(data_path(c.file)).format, "NIfTI");
  }
}

TEST(SharedData, DicomSeries) {
  REQUIRE_SHARED_DATA();
  const std::string dir = data_path("mr-dicom-series");
  const auto info = fvr::io::read_volume_info(dir);
  EXPECT_EQ(info.format, "DICOM series");
  EXPECT_EQ(info.slice_count, 44);
  EXPECT_EQ(info.size, (std::array<std::int64_t, 3>{640, 640, 44}));
  const Volume v = fvr::io::read_volume(dir, kGiB);
  expect_grid(v, {640, 640, 44}, {0.625, 0.625, 2.5}, 1e-3);
  // Each file's position along the slice normal: the volume must stack them in that order.
  const Vec3 normal = v.direction.column(2);
  std::vector<std::pair<double, std::string>> slices;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".dcm") {
      const auto s = fvr::io::read_volume_info(e.path().string());
      slices.emplace_back(fvr::dot(s.origin, normal), e.path().string());
    }
  ASSERT_EQ(slices.size(), 44u);
  std::sort(slices.begin(), slices.end());
  for (std::size_t k = 1; k < slices.size(); ++k)
    EXPECT_NEAR(slices[k].first - slices[k - 1].first, v.spacing.z, 1e-3) << "slice " << k;
  EXPECT_NEAR(fvr::dot(v.origin, normal), slices[0].first, 1e-3);
  for (int k : {0, 21, 43}) {
    const Image s = fvr::io::read_image(slices[k].second);
    ASSERT_EQ(s.width, 640);
    ASSERT_EQ(s.height, 640);
    bool same = true;
    for (int j = 0; j < 640 && same; ++j)
      for (int i = 0; i < 640 && same; ++i) same = s.at(i, j) == v.at(i, j, k);
    EXPECT_TRUE(same) << "slice " << k << " is not " << slices[k].second;
  }
}

// ---------------------------------------------------------------------------------------------
// Errors: each an fvr::Error with a message a user can act on.

// ---- Planes alone (a distributed render's slab): the planes read_volume_planes gives equal
// read_volume's (ITK's whole read) to the bit, with the whole volume's geometry, for the formats
// it reads in planes: MetaImage (ITK streams it) and raw NRRDs (attached or detached, any voxel
// type, either byte order, a byte skip); others (compressed or line-skipped NRRDs) are read by
// ITK alone.

// Random voxels of a 7 x 5 x 9 grid in NRRD type `type` (int16, float, ...), each byte order.
template <typename S>
std::string voxel_bytes(bool big_endian, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-100, 250);
  std::string out;
  for (int i = 0; i < 7 * 5 * 9; ++i) {
    const S v = static_cast<S>(
        std::is_signed_v<S> || std::is_floating_point_v<S> ? u(gen) : std::abs(u(gen)));
    char b[sizeof(S)];
    std::memcpy(b, &v, sizeof(S));
    if (big_endian) std::reverse(b, b + sizeof(S));
    out.append(b, sizeof(S));
  }
  return out;
}

void expect_planes_equal_whole(const std::string& path, bool in_planes) {
  EXPECT_EQ(fvr::io::can_read_planes(path), in_planes) << path;
  const Volume whole = fvr::io::read_volume(path, kGiB);
  for (auto [first, count] : {std::pair{0, 9}, std::pair{2, 4}, std::pair{8, 1}, std::pair{3, 0}}) {
    const fvr::VolumeSlab slab = fvr::io::read_volume_planes(path, first, count, kGiB);
    EXPECT_EQ(slab.geometry.size, whole.size) << path;
    EXPECT_EQ(slab.geometry.origin.x, whole.origin.x) << path;
    EXPECT_EQ(slab.geometry.direction.m[0][1], whole.direction.m[0][1]) << path;
    ASSERT_EQ(slab.data.size(), std::size_t(7 * 5) * count) << path;
    const std::size_t at = std::size_t(7 * 5) * first;
    EXPECT_TRUE(std::equal(slab.data.begin(), slab.data.end(), whole.data.begin() + at))
        << path << " planes " << first << " + " << count;
  }
}

TEST(VolumePlanes, EqualTheWholeRead) {
  TempDir tmp;
  const std::string grid =
      "dimension: 3\nsizes: 7 5 9\nspace: left-posterior-superior\n"
      "space directions: (0.8,0.1,0) (0,1.2,0) (0,0,2.5)\nspace origin: (-3,4,5.5)\n";
  // Attached, big-endian int16, a comment and a key-value pair
  write_bytes(tmp.file("a.nrrd"), "NRRD0004\n# a comment\ntype: int16\n" + grid +
                                      "endian: big\nk:=v: w\nencoding: raw\n\n" +
                                      voxel_bytes<std::int16_t>(true, 1));
  expect_planes_equal_whole(tmp.file("a.nrrd"), true);
  // Detached float with 12 bytes skipped
  write_bytes(tmp.file("d.nhdr"), "NRRD0004\ntype: float\n" + grid +
                                      "endian: little\nencoding: raw\nbyte skip: 12\n"
                                      "data file: d.raw\n");
  write_bytes(tmp.file("d.raw"), std::string(12, 'x') + voxel_bytes<float>(false, 2));
  expect_planes_equal_whole(tmp.file("d.nhdr"), true);
  // Attached uint8 at the end of the file (byte skip -1), CRLF lines
  write_bytes(tmp.file("u.nrrd"),
              "NRRD0004\r\ntype: uint8\r\ndimension: 3\r\nsizes: 7 5 9\r\n"
              "encoding: raw\r\nbyte skip: -1\r\n\r\njunk" +
                  voxel_bytes<std::uint8_t>(false, 3));
  expect_planes_equal_whole(tmp.file("u.nrrd"), true);
  // Double, big-endian, detached, no skip
  write_bytes(tmp.file("e.nhdr"),
              "NRRD0004\ntype: double\n" + grid + "endian: big\nencoding: raw\ndata file: e.raw\n");
  write_bytes(tmp.file("e.raw"), voxel_bytes<double>(true, 4));
  expect_planes_equal_whole(tmp.file("e.nhdr"), true);
  // A line skip: read by ITK alone
  write_bytes(tmp.file("l.nhdr"), "NRRD0004\ntype: int16\n" + grid +
                                      "endian: little\nencoding: raw\nline skip: 1\n"
                                      "data file: l.raw\n");
  write_bytes(tmp.file("l.raw"), "first line\n" + voxel_bytes<std::int16_t>(false, 5));
  expect_planes_equal_whole(tmp.file("l.nhdr"), false);
  // MetaImage (ITK streams it) and NRRD as fvr writes them
  Volume v = random_volume({7, 5, 9});
  fvr::io::write_volume(v, tmp.file("m.mhd"));
  expect_planes_equal_whole(tmp.file("m.mhd"), true);
  fvr::io::write_volume(v, tmp.file("w.nrrd"));
  expect_planes_equal_whole(tmp.file("w.nrrd"), fvr::io::can_read_planes(tmp.file("w.nrrd")));
}

TEST(VolumePlanes, TruncatedRawNrrdIsAnError) {
  TempDir tmp;
  write_bytes(tmp.file("t.nrrd"),
              "NRRD0004\ntype: float\ndimension: 3\nsizes: 7 5 9\n"
              "endian: little\nencoding: raw\n\n" +
                  voxel_bytes<float>(false, 6).substr(0, 1000));
  const std::string path = tmp.file("t.nrrd");
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume_planes(path, 0, 2, kGiB); }),
                  "cannot read '" + path + "'");
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume_planes(path, 7, 2, kGiB); }), "truncated");
}

TEST(VolumeErrors, MissingFile) {
  const std::string msg = error_of([] { fvr::io::read_volume("/nonexistent/x.nrrd", kGiB); });
  EXPECT_CONTAINS(msg, "cannot read '/nonexistent/x.nrrd'");
  EXPECT_CONTAINS(msg, "no such file");
  EXPECT_CONTAINS(error_of([] { fvr::io::read_volume_info("/nonexistent/x.nrrd"); }),
                  "no such file");
}

TEST(VolumeErrors, UnknownFormat) {
  TempDir tmp;
  write_bytes(tmp.file("notes.txt"), "just some text, not an image\n");
  const std::string msg = error_of([&] { fvr::io::read_volume(tmp.file("notes.txt"), kGiB); });
  EXPECT_CONTAINS(msg, tmp.file("notes.txt"));
  EXPECT_CONTAINS(msg, "not recognised");
  EXPECT_CONTAINS(msg, ".nrrd");
  EXPECT_CONTAINS(msg, "DICOM");
}

TEST(VolumeErrors, FolderWithoutDicom) {
  TempDir tmp;
  write_bytes(tmp.file("readme.txt"), "not dicom");
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(tmp.path().string(), kGiB); }),
                  "no DICOM series");
}

class TruncatedFile : public ::testing::TestWithParam<const char*> {};

TEST_P(TruncatedFile, IsAnError) {
  TempDir tmp;
  const std::string path = tmp.file(std::string("cut") + GetParam());
  fvr::io::write_volume(random_volume({16, 16, 16}), path);
  fs::resize_file(path, fs::file_size(path) / 2);
  const std::string msg = error_of([&] { fvr::io::read_volume(path, kGiB); });
  EXPECT_CONTAINS(msg, "cannot read '" + path + "'");
}

INSTANTIATE_TEST_SUITE_P(Formats, TruncatedFile,
                         ::testing::Values(".nrrd", ".mha", ".nii", ".nii.gz", ".vtk"),
                         [](const auto& p) {
                           std::string s = p.param + 1;
                           std::replace(s.begin(), s.end(), '.', '_');
                           return s;
                         });

TEST(VolumeErrors, TruncatedDetachedData) {
  for (const char* ext : {".nhdr", ".mhd"}) {
    TempDir tmp;
    const std::string path = tmp.file(std::string("cut") + ext);
    fvr::io::write_volume(random_volume({16, 16, 16}), path);
    fs::resize_file(tmp.file("cut.raw"), fs::file_size(tmp.file("cut.raw")) - 100);
    EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(path, kGiB); }),
                    "cannot read '" + path + "'");
    fs::remove(tmp.file("cut.raw"));
    EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(path, kGiB); }),
                    "cannot read '" + path + "'");
  }
}

TEST(VolumeErrors, RandomBytes) {
  TempDir tmp;
  std::mt19937 rng(7);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(rng());
  for (const char* name : {"junk.nrrd", "junk.nii", "junk.mha", "junk.vtk", "junk.nii.gz"}) {
    write_bytes(tmp.file(name), junk);
    EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(tmp.file(name), kGiB); }),
                    "cannot read '" + tmp.file(name) + "'");
  }
}

TEST(VolumeErrors, RgbAndVectorVolumes) {
  TempDir tmp;
  write_nrrd(tmp.file("rgb.nrrd"),
             "type: uint8\ndimension: 4\nsizes: 3 4 4 4\nkinds: RGB-color domain domain domain\n",
             3 * 64);
  std::string msg = error_of([&] { fvr::io::read_volume(tmp.file("rgb.nrrd"), kGiB); });
  EXPECT_CONTAINS(msg, "has 3 components (RGB/vector)");
  EXPECT_CONTAINS(msg, "scalar volume");
  write_nrrd(tmp.file("vec.nrrd"),
             "type: float\ndimension: 4\nsizes: 2 4 4 4\nkinds: vector domain domain domain\n",
             4 * 2 * 64);
  msg = error_of([&] { fvr::io::read_volume(tmp.file("vec.nrrd"), kGiB); });
  EXPECT_CONTAINS(msg, "has 2 components");
}

TEST(VolumeErrors, TwoAndFourDimensions) {
  TempDir tmp;
  Image img(5, 4, 1.0);
  fvr::io::write_image(img, tmp.file("flat.nrrd"), {});
  fvr::io::write_image(img, tmp.file("flat.png"), {});
  for (const char* name : {"flat.nrrd", "flat.png"})
    EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(tmp.file(name), kGiB); }),
                    "is a 2-D image; fvr needs a 3-D volume");
  write_nrrd(tmp.file("t.nrrd"), "type: float\ndimension: 4\nsizes: 2 2 2 2\n", 4 * 16);
  EXPECT_CONTAINS(error_of([&] { fvr::io::read_volume(tmp.file("t.nrrd"), kGiB); }),
                  "is a 4-D image");
}

TEST(VolumeErrors, ZeroSpacing) {
  TempDir tmp;
  write_nrrd(tmp.file("z.nrrd"), "type: float\ndimension: 3\nsizes: 2 2 2\nspacings: 0 1 1\n",
             4 * 8);
  const std::string msg = error_of([&] { fvr::io::read_volume(tmp.file("z.nrrd"), kGiB); });
  EXPECT_CONTAINS(msg, "cannot read '" + tmp.file("z.nrrd") + "'");
  EXPECT_CONTAINS(msg, "spacing");
}

TEST(VolumeErrors, NegativeSpacing) {
  TempDir tmp;
  write_nrrd(tmp.file("n.nrrd"), "type: float\ndimension: 3\nsizes: 2 2 2\nspacings: 1 -2 1\n",
             4 * 8);
  const std::string msg = error_of([&] { fvr::io::read_volume(tmp.file("n.nrrd"), kGiB); });
  EXPECT_CONTAINS(msg, tmp.file("n.nrrd"));
  EXPECT_CONTAINS(msg, "spacing -2 on axis 1");
}

TEST(VolumeErrors, NotEnoughMemory) {
  TempDir tmp;
  fvr::io::write_volume(random_volume({16, 16, 16}), tmp.file("v.nrrd"));
  const std::string msg = error_of([&] { fvr::io::read_volume(tmp.file("v.nrrd"), 1000); });
  EXPECT_CONTAINS(msg, "GiB");
  EXPECT_CONTAINS(msg, "16 x 16 x 16");
  // Exactly enough is enough.
  EXPECT_NO_THROW(fvr::io::read_volume(tmp.file("v.nrrd"), 16 * 16 * 16 * sizeof(float)));
}

TEST(WriteErrors, MissingFolderLeavesNothing) {
  TempDir tmp;
  const std::string path = tmp.file("no/such/folder/out.png");
  const std::string msg = error_of([&] { fvr::io::write_image(Image(4, 4, 1), path, {}); });
  EXPECT_CONTAINS(msg, "does not exist");
  EXPECT_CONTAINS(msg, tmp.file("no/such/folder"));
  EXPECT_TRUE(tmp.entries().empty());
  EXPECT_THROW(fvr::io::write_volume(random_volume({2, 2, 2}), tmp.file("nope/v.nrrd")),
               fvr::Error);
  EXPECT_TRUE(tmp.entries().empty());
}

TEST(WriteErrors, FailedWriteLeavesNothing) {
  TempDir tmp;
  EXPECT_THROW(fvr::io::write_atomically(tmp.file("x.nhdr"),
                                         [](const std::string& p) {
                                           write_bytes(p, "half");
                                           write_bytes(p + ".raw", "data");
                                           throw std::runtime_error("disk full");
                                         }),
               std::runtime_error);
  EXPECT_TRUE(tmp.entries().empty());
}

TEST(WriteErrors, UsageErrors) {
  TempDir tmp;
  const Image img(4, 4, 1);
  OutputOptions opt;
  opt.bit_depth = 12;
  EXPECT_THROW(fvr::io::write_image(img, tmp.file("a.png"), opt), fvr::UsageError);
  opt.bit_depth = 8;
  opt.window = std::make_pair(2.0, 2.0);
  EXPECT_THROW(fvr::io::write_image(img, tmp.file("a.png"), opt), fvr::UsageError);
  try {
    fvr::io::write_image(img, tmp.file("a.jpg"), {});
    ADD_FAILURE() << "no UsageError";
  } catch (const fvr::UsageError& e) {
    EXPECT_CONTAINS(e.what(), ".png");
    EXPECT_CONTAINS(e.what(), ".tiff");
  }
  EXPECT_TRUE(tmp.entries().empty());
}

// ---------------------------------------------------------------------------------------------
// Image output.

TEST(ImageOutput, SupportedExtensions) {
  for (const char* p : {"a.png", "b.NRRD", "c.nhdr", "d.mha", "e.mhd", "f.nii", "g.nii.gz", "h.tif",
                        "dir.x/i.tiff"})
    EXPECT_TRUE(fvr::io::is_supported_image_extension(p)) << p;
  for (const char* p : {"a.jpg", "b.gz", "c", "d.vtk", ".nii.gz", "png"})
    EXPECT_FALSE(fvr::io::is_supported_image_extension(p)) << p;
}

TEST(ImageOutput, AutoWindow) {
  Image ramp(1000, 1, 1);
  for (int i = 0; i < 1000; ++i) ramp.at(i, 0) = float(999 - i);
  const auto [lo, hi] = fvr::io::auto_window(ramp);
  EXPECT_NEAR(lo, 0.005 * 999, 1e-9);
  EXPECT_NEAR(hi, 0.995 * 999, 1e-9);
  for (float c : {0.f, 5.f, -3.f}) {
    Image flat(8, 8, 1);
    std::fill(flat.pixels.begin(), flat.pixels.end(), c);
    const auto w = fvr::io::auto_window(flat);
    EXPECT_GT(w.second, w.first);
  }
}

// Row 0: 0..10, row 1: 10..0, row 2: outside the window; window (0, 10).
Image ramp_image() {
  Image img(11, 3, 0.5);
  for (int i = 0; i < 11; ++i) {
    img.at(i, 0) = float(i);
    img.at(i, 1) = float(10 - i);
    img.at(i, 2) = i % 2 ? 25.f : -7.f;
  }
  return img;
}

TEST(ImageOutput, PngLevels) {
  TempDir tmp;
  const Image img = ramp_image();
  for (int bits : {8, 16}) {
    for (bool invert : {false, true}) {
      SCOPED_TRACE(std::to_string(bits) + " bit, invert " + std::to_string(invert));
      OutputOptions opt;
      opt.window = std::make_pair(0.0, 10.0);
      opt.bit_depth = bits;
      opt.invert = invert;
      const std::string path = tmp.file("r" + std::to_string(bits) + (invert ? "i" : "") + ".png");
      fvr::io::write_image(img, path, opt);
      const Image back = fvr::io::read_image(path);
      ASSERT_EQ(back.width, 11);
      ASSERT_EQ(back.height, 3);
      const double full = bits == 8 ? 255 : 65535;
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 11; ++i) {
          const double v = std::clamp(img.at(i, j) / 10.0, 0.0, 1.0);
          const double expected = std::round((invert ? v : 1 - v) * full);
          EXPECT_EQ(back.at(i, j), expected) << "pixel " << i << "," << j;
        }
      // By default dense (high) is dark: value 10 at row 0 right is black, 0 is white.
      EXPECT_EQ(back.at(10, 0), invert ? full : 0);
      EXPECT_EQ(back.at(0, 0), invert ? 0 : full);
      EXPECT_EQ(back.at(5, 1), bits == 8 ? 128 : 32768);
    }
  }
}

TEST(ImageOutput, FloatRoundTrip) {
  TempDir tmp;
  Image img(6, 4, 0.37);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  for (float& x : img.pixels) x = u(rng);
  for (const char* name : {"f.nrrd", "f.tif", "f.mha", "f.nii.gz", "f.nhdr"}) {
    SCOPED_TRACE(name);
    fvr::io::write_image(img, tmp.file(name), {});
    const Image back = fvr::io::read_image(tmp.file(name));
    ASSERT_EQ(back.width, 6);
    ASSERT_EQ(back.height, 4);
    EXPECT_EQ(back.pixels, img.pixels);
  }
  // Pixel spacing and the centred origin, as recorded in the NRRD.
  const auto info = fvr::io::read_volume_info(tmp.file("f.nrrd"));
  EXPECT_EQ(info.dimensions, 2);
  EXPECT_NEAR(info.spacing.x, 0.37, 1e-12);
  EXPECT_NEAR(info.spacing.y, 0.37, 1e-12);
  EXPECT_NEAR(info.origin.x, -2.5 * 0.37, 1e-12);
  EXPECT_NEAR(info.origin.y, -1.5 * 0.37, 1e-12);
  EXPECT_NEAR(fvr::io::read_image(tmp.file("f.nrrd")).pixel_spacing, 0.37, 1e-12);
}

TEST(ImageOutput, OneFileEach) {
  const Image img = ramp_image();
  for (const char* name : {"o.png", "o.nrrd", "o.mha", "o.nii", "o.nii.gz", "o.tif", "o.tiff"}) {
    TempDir tmp;
    fvr::io::write_image(img, tmp.file(name), {});
    EXPECT_EQ(tmp.entries(), std::vector<std::string>{name});
  }
  for (const char* name : {"o.nhdr", "o.mhd"}) {
    TempDir tmp;
    fvr::io::write_image(img, tmp.file(name), {});
    EXPECT_EQ(tmp.entries(), (std::vector<std::string>{name, "o.raw"}));
    EXPECT_EQ(fvr::io::read_image(tmp.file(name)).pixels, img.pixels);
  }
}

}  // namespace
