// The command line: results, exit codes and messages for good and bad input.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>

#include "cli_support.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "fvr/io/volume_io.h"
#include "fvr/phantom.h"

namespace fs = std::filesystem;
using namespace fvr;

namespace {

using Result = fvr::testing::CommandResult;

class Cli : public fvr::testing::CliTest {
 protected:
  // A hand-written NRRD header with raw data.
  std::string nrrd(const std::string& name, const std::string& header, const std::string& data) {
    std::ofstream out(path(name), std::ios::binary);
    out << "NRRD0004\n" << header << "encoding: raw\nendian: little\n\n" << data;
    return path(name);
  }

  std::string float_volume(const std::string& name, std::vector<float> values, int n) {
    std::string data(reinterpret_cast<const char*>(values.data()), values.size() * 4);
    const std::string s = std::to_string(n);
    return nrrd(name, "type: float\ndimension: 3\nsizes: " + s + " " + s + " " + s + "\n", data);
  }
};

#define EXPECT_MESSAGE(result, text) \
  EXPECT_NE((result).output.find(text), std::string::npos) << (result).output

}  // namespace

TEST_F(Cli, RendersThePhantomByDefault) {
  const Result r = run("render --size-3d 32 -o " + path("p.png"));
  EXPECT_EQ(r.status, 0) << r.output;
  const Image img = io::read_image(path("p.png"));
  EXPECT_EQ(img.width, 32);
  EXPECT_EQ(img.height, 32);
  float lo = 1e9, hi = -1e9;
  for (float p : img.pixels) lo = std::min(lo, p), hi = std::max(hi, p);
  EXPECT_GT(hi - lo, 100);  // not blank
  EXPECT_MESSAGE(r, "1 view 32x32");
}

TEST_F(Cli, FloatOutputIsTheLineIntegral) {
  // A blob phantom rendered to NRRD equals its closed-form projection.
  const Result r =
      run("render --phantom blobs --size-3d 40 --view-dir 1,2,0.5 -o " + path("b.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  const Image img = io::read_image(path("b.nrrd"));
  const Volume v = blob_phantom(40);
  ViewRequest req;
  req.direction = {1, 2, 0.5};
  const View view = resolve_view(req, v.geometry());
  const Image truth = blob_projection(blob_phantom_blobs(40), view);
  ASSERT_EQ(img.width, truth.width);
  ASSERT_EQ(img.height, truth.height);
  double err = 0, peak = 0;
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    err = std::max(err, std::abs(double(img.pixels[i]) - truth.pixels[i]));
    peak = std::max(peak, double(truth.pixels[i]));
  }
  EXPECT_LE(err / peak, 1e-3);
}

TEST_F(Cli, OrbitWritesNumberedFrames) {
  const Result r = run("render --size-3d 24 --orbit 3 -o " + path("o_%02d.png"));
  EXPECT_EQ(r.status, 0) << r.output;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(fs::exists(path("o_0" + std::to_string(i) + ".png")));
  EXPECT_FALSE(fs::exists(path("o_03.png")));
  const Result bad = run("render --size-3d 24 --orbit 3 -o " + path("o.png"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_MESSAGE(bad, "%03d");
}

TEST_F(Cli, MissingFile) {
  const Result r = run("render " + path("nope.nrrd") + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "nope.nrrd");
  EXPECT_MESSAGE(r, "no such file");
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, TruncatedFile) {
  const std::string f = float_volume("t.nrrd", std::vector<float>(4096, 1.f), 16);
  fs::resize_file(f, fs::file_size(f) / 2);
  const Result r = run("render " + f + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "cannot read");
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, CorruptFile) {
  std::mt19937 rng(1);
  for (const char* name : {"c.nrrd", "c.nii", "c.mha"}) {
    std::ofstream out(path(name), std::ios::binary);
    for (int i = 0; i < 3000; ++i) out.put(static_cast<char>(rng()));
    out.close();
    const Result r = run("render " + path(name) + " -o " + path("x.png"));
    EXPECT_EQ(r.status, 1) << name << ": " << r.output;
    EXPECT_MESSAGE(r, name);
  }
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, MultiComponentImage) {
  // Three components render in colour (colour_cli_test); any other count is refused.
  const std::string f = nrrd("rgba.nrrd",
                             "type: uchar\ndimension: 4\nsizes: 4 8 8 8\nkinds: RGBA-color domain "
                             "domain domain\n",
                             std::string(4 * 512, '\x40'));
  const Result r = run("render " + f + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "4 components");
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, TwoDimensionalImage) {
  const std::string f =
      nrrd("flat.nrrd", "type: uchar\ndimension: 2\nsizes: 8 8\n", std::string(64, '\x10'));
  const Result r = run("render " + f + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "2-D");
}

TEST_F(Cli, ZeroAndNegativeSpacing) {
  for (const char* sp : {"0 1 1", "1 -2 1"}) {
    const std::string f = nrrd(
        "s.nrrd", std::string("type: uchar\ndimension: 3\nsizes: 4 4 4\nspacings: ") + sp + "\n",
        std::string(64, '\x10'));
    const Result r = run("render " + f + " -o " + path("x.png"));
    EXPECT_EQ(r.status, 1) << sp;
    EXPECT_MESSAGE(r, "spacing");
  }
}

TEST_F(Cli, NanVoxels) {
  std::vector<float> v(512, 1.f);
  v[5] = std::numeric_limits<float>::quiet_NaN();
  v[77] = std::numeric_limits<float>::infinity();
  v[300] = std::numeric_limits<float>::quiet_NaN();
  const std::string f = float_volume("nan.nrrd", v, 8);
  const Result r = run("render " + f + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "3 NaN or infinite voxels");
  EXPECT_MESSAGE(r, "--nan-as");
  const Result ok = run("render " + f + " --nan-as 0 -o " + path("x.png"));
  EXPECT_EQ(ok.status, 0) << ok.output;
}

TEST_F(Cli, BadViews) {
  const std::string base = "render --size-3d 16 -o " + path("x.png") + " ";
  Result r = run(base + "--view-dir 0,0,0");
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "zero vector");
  r = run(base + "--view-dir 0,0,1");
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "parallel");
  r = run(base + "--size 0x10");
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "at least 1x1");
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, RefusesWhatDoesNotFitInMemory) {
  Result r = run("render --size-3d 16 --size 1000000x1000000 -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "needs");
  EXPECT_MESSAGE(r, "GiB");
  r = run("render --size-3d 4000 -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "needs");
  EXPECT_MESSAGE(r, "GiB");
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, MalformedNumbers) {
  const std::string base = "render --size-3d 16 -o " + path("x.png") + " ";
  const std::pair<const char*, const char*> cases[] = {{"--view-dir 1,a,0", "--view-dir"},
                                                       {"--view-dir 1,0", "--view-dir"},
                                                       {"--up 0,0,1e999", "--up"},
                                                       {"--azimuth abc", "--azimuth"},
                                                       {"--azimuth nan", "--azimuth"},
                                                       {"--size 12xq", "--size"},
                                                       {"--size 12.5x3", "--size"},
                                                       {"--tolerance x", "--tolerance"},
                                                       {"--tolerance -1", "--tolerance"},
                                                       {"--pixel-spacing -1", "--pixel-spacing"},
                                                       {"--window 5,1", "--window"},
                                                       {"--window 1,2,3", "--window"},
                                                       {"--kernel-width 3.5", "--kernel-width"},
                                                       {"--center 1,2,x", "--center"},
                                                       {"--size-3d 1e3", "--size-3d"},
                                                       {"--pad 0.5", "--pad"},
                                                       {"--threads -2", "--threads"},
                                                       {"--bit-depth 12", "--bit-depth"},
                                                       {"--kernel gauss", "gauss"},
                                                       {"--method magic", "--method"},
                                                       {"--background abc", "--background"},
                                                       {"--reduction blocking", "under mpiexec"},
                                                       {"--frobnicate", "frobnicate"}};
  for (const auto& [flag, text] : cases) {
    const Result r = run(base + flag);
    EXPECT_EQ(r.status, 2) << flag << ": " << r.output;
    EXPECT_MESSAGE(r, text);
  }
  EXPECT_FALSE(fs::exists(path("x.png")));
}

// The core checks the spectrum's values (fvr::OptionError naming the option); every command
// that takes the spectrum's flags reports them under the flag's own name, exit 2.
TEST_F(Cli, OptionErrorsNameTheFlagInEveryCommand) {
  const std::string stack = path("s.nrrd"), views = path("v.json"), vol = path("vol.nrrd");
  ASSERT_EQ(run("phantom blobs --size-3d 32 -o " + vol).status, 0);
  ASSERT_EQ(
      run("render " + vol + " --orbit 3 --stack " + stack + " --geometry " + views + " -q").status,
      0);
  const std::string commands[] = {"render " + vol + " -o " + path("x.png") + " ",
                                  "bench --phantom blobs --size-3d 32 --views 1 --raysum-views 0 ",
                                  "backproject " + stack + " --geometry " + views + " --like " +
                                      vol + " -o " + path("b.nrrd") + " ",
                                  "reconstruct " + stack + " --geometry " + views + " --like " +
                                      vol + " -o " + path("r.nrrd") + " "};
  const std::pair<const char*, const char*> cases[] = {
      {"--pad 0.5", "--pad: the padding factor must be at least 1"},
      {"--kernel-width -2", "--kernel-width: must be positive"},
      {"--tolerance -1", "--tolerance: must be a positive number"},
      {"--tolerance 1e-9", "--tolerance: below 2e-7 cannot be met"}};
  for (const std::string& command : commands)
    for (const auto& [flag, text] : cases) {
      const Result r = run(command + flag);
      EXPECT_EQ(r.status, 2) << command << flag << ": " << r.output;
      EXPECT_MESSAGE(r, text);
    }
  const Result r = run("render " + vol + " --orbit 2 --tilt-axis 0,0,0 -o " + path("t_%d.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "--tilt-axis: the axis is the zero vector");
  EXPECT_FALSE(fs::exists(path("x.png")));
  EXPECT_FALSE(fs::exists(path("b.nrrd")));
  EXPECT_FALSE(fs::exists(path("r.nrrd")));
}

TEST_F(Cli, BadOutput) {
  Result r = run("render --size-3d 16 -o " + path("x.jpg"));
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "unsupported extension");
  r = run("render --size-3d 16 -o " + path("missing/x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "does not exist");
}

TEST_F(Cli, InputIsNotModified) {
  const std::string f = float_volume("in.nrrd", std::vector<float>(4096, 2.f), 16);
  const auto before = fs::last_write_time(f);
  std::ifstream a(f, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(a)), {});
  const Result r = run("render " + f + " --background auto --hu -o " + path("x.nrrd"));
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream b(f, std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(b)), {}), bytes);
  EXPECT_EQ(fs::last_write_time(f), before);
}

TEST_F(Cli, HounsfieldAndBackground) {
  // A constant -1000 HU (air) volume is zero attenuation; +1000 HU is twice water.
  const std::string air = float_volume("air.nrrd", std::vector<float>(4096, -1000.f), 16);
  Result r = run("render " + air + " --hu -o " + path("air_out.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (float p : io::read_image(path("air_out.nrrd")).pixels) EXPECT_NEAR(p, 0, 1e-6);
  const std::string bone = float_volume("bone.nrrd", std::vector<float>(4096, 1000.f), 16);
  r = run("render " + bone + " --hu --mu-water 0.02 -o " + path("bone_out.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  const Image img = io::read_image(path("bone_out.nrrd"));
  EXPECT_NEAR(img.at(8, 8), 16 * 0.04, 1e-3);  // 16 voxels of unit spacing at 0.04 per mm
  // --background auto removes the constant surround entirely
  r = run("render " + bone + " --background auto -o " + path("flat.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (float p : io::read_image(path("flat.nrrd")).pixels) EXPECT_NEAR(p, 0, 1e-3);
}

TEST_F(Cli, RaysumMatchesFourier) {
  ASSERT_EQ(run("render --phantom blobs --size-3d 40 --view-dir 1,1,0 -o " + path("f.nrrd")).status,
            0);
  ASSERT_EQ(run("render --phantom blobs --size-3d 40 --view-dir 1,1,0 --method raysum -o " +
                path("r.nrrd"))
                .status,
            0);
  const Image f = io::read_image(path("f.nrrd")), r = io::read_image(path("r.nrrd"));
  double err = 0, peak = 0;
  for (std::size_t i = 0; i < f.pixels.size(); ++i) {
    err = std::max(err, std::abs(double(f.pixels[i]) - r.pixels[i]));
    peak = std::max(peak, double(f.pixels[i]));
  }
  EXPECT_LE(err / peak, 3e-2);
  EXPECT_GT(err / peak, 1e-5);  // two different methods
}

TEST_F(Cli, FilterAndLevel) {
  // A high-boost sharpens (larger range), a coarse level smooths (smaller range).
  const std::string base = "render --phantom blobs --size-3d 40 --view-dir 1,1,0 -o ";
  ASSERT_EQ(run(base + path("p.nrrd")).status, 0);
  ASSERT_EQ(run(base + path("h.nrrd") + " --filter highboost:4,0.1").status, 0);
  ASSERT_EQ(run(base + path("l.nrrd") + " --level 3").status, 0);
  const auto range = [&](const char* name) {
    const Image img = io::read_image(path(name));
    const auto [lo, hi] = std::minmax_element(img.pixels.begin(), img.pixels.end());
    return *hi - *lo;
  };
  EXPECT_GT(range("h.nrrd"), 1.05 * range("p.nrrd"));
  EXPECT_LT(range("l.nrrd"), 0.95 * range("p.nrrd"));
  const Result e = run(base + path("e.nrrd") + " --energy-threshold 1e-4");
  EXPECT_EQ(e.status, 0) << e.output;
  EXPECT_MESSAGE(e, "skipped");
  EXPECT_MESSAGE(e, "error bound");
  const Result r = run(base + path("x.nrrd") + " --level 1 --method raysum");
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "--method fourier");
}

TEST_F(Cli, DepthCueAndShade) {
  // The lit blob phantom written to NRRD equals its closed-form lit projection.
  const Result r =
      run("render --phantom blobs --size-3d 40 --view-dir 1,2,0.5 --depth-cue 0.9 --shade "
          "1,0.5,-1,0.2 -o " +
          path("lit.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_MESSAGE(r, "depth cue 0.9, shade light (1, 0.5, -1) ambient 0.2");
  const Image img = io::read_image(path("lit.nrrd"));
  const Volume v = blob_phantom(40);
  ViewRequest req;
  req.direction = {1, 2, 0.5};
  const View view = resolve_view(req, v.geometry());
  Lighting light = Lighting::parse_shade("1,0.5,-1,0.2");
  light.depth_cue = 0.9;
  const Image truth = blob_lit_projection(blob_phantom_blobs(40), view, light, v.geometry());
  ASSERT_EQ(img.pixels.size(), truth.pixels.size());
  double err = 0, peak = 0;
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    err = std::max(err, std::abs(double(img.pixels[i]) - truth.pixels[i]));
    peak = std::max(peak, std::abs(double(truth.pixels[i])));
  }
  EXPECT_LE(err / peak, 1e-3);

  // Bad values: usage errors, nothing written
  const std::string base = "render --phantom blobs --size-3d 24 -o " + path("bad.png");
  for (const auto& [flags, message] : std::vector<std::pair<std::string, std::string>>{
           {"--depth-cue 1.5", "between 0 and 1"},
           {"--depth-cue x", "--depth-cue"},
           {"--depth-cue exp:0.1", "exponential"},
           {"--shade 1,0", "3 or 4 numbers"},
           {"--shade 0,0,0", "zero"},
           {"--shade 1,0,0,2", "ambient"},
           {"--shade 1,0,0 --method raysum", "--method fourier"},
           {"--depth-cue 0.5 --transform hartley", "--transform fourier"},
           {"--depth-cue 0.5 --energy-threshold 0.01", "--energy-threshold"}}) {
    const Result b = run(base + " " + flags);
    EXPECT_EQ(b.status, 2) << flags << ": " << b.output;
    EXPECT_MESSAGE(b, message);
    EXPECT_FALSE(fs::exists(path("bad.png"))) << flags;
  }

  // The bench times the lit views beside the plain ones
  const Result bench =
      run("bench --phantom blobs --size-3d 32 --views 3 --raysum-views 1 --size 48x48 --json "
          "--depth-cue 1 --shade 0,0,1");
  ASSERT_EQ(bench.status, 0) << bench.output;
  const auto line = bench.output.substr(bench.output.find('{'));
  const auto j = nlohmann::json::parse(line.substr(0, line.find('\n')));
  EXPECT_GT(j.at("lit_ms_median").get<double>(), 0);
  EXPECT_NEAR(j.at("lit_ratio").get<double>(),
              j.at("lit_ms_median").get<double>() / j.at("fourier_ms_median").get<double>(), 0.01);
}

TEST_F(Cli, BenchPrintsJson) {
  const Result r =
      run("bench --phantom blobs --size-3d 32 --views 3 --raysum-views 1 --size 48x48 --json");
  EXPECT_EQ(r.status, 0) << r.output;
  for (const char* key :
       {"\"prepare_s\"", "\"fourier_ms_median\"", "\"raysum_ms_median\"", "\"ratio\"",
        "\"peak_rss_mb\"", "\"threads\"", "\"volume\"", "\"image\": \"48x48\"", "\"kernel\"",
        "\"fft2d_ms_median\"", "\"fft2d_ratio\""})
    EXPECT_MESSAGE(r, key);
  // The yardstick: FFTW's 48 x 48 inverse alone, and the ratio of a view to it (which of the
  // two is larger is the bench's to measure, not a test's: under ctest -j the two timings meet
  // different loads)
  const auto line = r.output.substr(r.output.find('{'));
  const auto j = nlohmann::json::parse(line.substr(0, line.find('\n')));
  const double fft = j.at("fft2d_ms_median"), view = j.at("fourier_ms_median");
  EXPECT_GT(fft, 0);
  EXPECT_GT(view, 0);
  EXPECT_NEAR(j.at("fft2d_ratio").get<double>(), view / fft, 0.01 * view / fft + 0.01);
  EXPECT_EQ(run("bench --phantom blobs --size-3d 32 --views 0").status, 2);
}

TEST_F(Cli, FilterDesignAndKernelFile) {
  Result r = run("filter design --method pocs --width 3 --pad 1 -o " + path("f.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(path("f.json"));
  const std::string json((std::istreambuf_iterator<char>(in)), {});
  for (const char* key : {"\"taps\"", "\"spatial_response\"", "\"premultiplication\"",
                          "\"cosines\"", "\"residuals\"", "\"width\": 3"})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  // Rendering with the file equals rendering with the kernel designed on the fly
  ASSERT_EQ(run("render --phantom blobs --size-3d 40 --kernel-file " + path("f.json") + " -o " +
                path("a.nrrd"))
                .status,
            0);
  ASSERT_EQ(run("render --phantom blobs --size-3d 40 --kernel pocs --kernel-width 3 --pad 2 -o " +
                path("b.nrrd"))
                .status,
            0);
  EXPECT_EQ(io::read_image(path("a.nrrd")).pixels, io::read_image(path("b.nrrd")).pixels);
  // Bad files
  std::ofstream(path("bad.json")) << "{ not json";
  r = run("render --size-3d 16 --kernel-file " + path("bad.json") + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_MESSAGE(r, "not a filter file");
  r = run("render --size-3d 16 --kernel-file " + path("none.json") + " -o " + path("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_MESSAGE(r, "none.json");
}

TEST_F(Cli, InfoDescribesTheVolume) {
  const std::string f =
      nrrd("i.nrrd", "type: ushort\ndimension: 3\nsizes: 4 5 6\nspacings: 0.5 1 2\n",
           std::string(240, '\x01'));
  const Result r = run("info " + f);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_MESSAGE(r, "4 x 5 x 6");
  EXPECT_MESSAGE(r, "0.5 1 2");
  EXPECT_MESSAGE(r, "uint16");
  EXPECT_MESSAGE(r, "257 .. 257");
  EXPECT_MESSAGE(r, "spectrum");
  EXPECT_EQ(run("info").status, 0);  // the default phantom
  EXPECT_EQ(run("").status, 2);      // no subcommand
  EXPECT_EQ(run("render --help").status, 0);
}

// No output may be one of the inputs: the volume itself, through a link or another name, its
// detached data file, an orbit frame, or an option's file. Refused before any work, exit 2,
// the input unchanged.
TEST_F(Cli, NeverOverwritesAnInput) {
  const std::string f = float_volume("in.nrrd", std::vector<float>(4096, 2.f), 16);
  std::ofstream(path("in.nhdr"))
      << "NRRD0004\ntype: float\ndimension: 3\nsizes: 16 16 16\nencoding: raw\n"
         "endian: little\ndata file: in.raw\n\n";
  {
    std::ofstream raw(path("in.raw"), std::ios::binary);
    const std::vector<float> v(4096, 1.f);
    raw.write(reinterpret_cast<const char*>(v.data()), 4096 * 4);
  }
  fs::create_symlink(f, path("link.nrrd"));
  fs::copy_file(f, path("fr001.nrrd"));
  const auto bytes = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  const std::string original = bytes(f), original_raw = bytes(path("in.raw"));
  for (const std::string& args :
       {"render " + f + " -o " + f, "render " + f + " -o " + path("link.nrrd"),
        "render " + path("link.nrrd") + " -o " + f,
        "render " + f + " -o " + dir_.string() + "/./in.nrrd",
        "render " + path("in.nhdr") + " -o " + path("in.raw"),
        "render " + path("in.nhdr") + " -o " + path("in.nhdr"),
        "render " + path("fr001.nrrd") + " --orbit 2 -o " + path("fr%03d.nrrd")}) {
    const Result r = run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_MESSAGE(r, "is the input");
  }
  EXPECT_EQ(bytes(f), original);
  EXPECT_EQ(bytes(path("in.raw")), original_raw);
  EXPECT_TRUE(fs::is_symlink(path("link.nrrd")));
}

TEST_F(Cli, BoundsOnOrbitsThreadsAndPixelSpacing) {
  Result r = run("render --size-3d 16 --orbit 0 -o " + path("o_%03d.png"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(path("o_%03d.png")));
  r = run("render --size-3d 16 --orbit 1000000 -o " + path("o_%03d.png"));
  EXPECT_EQ(r.status, 2) << r.output;
  r = run("render --size-3d 16 --threads 10000 -o " + path("t.png"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_MESSAGE(r, "--threads");
  // Pixels so small that the lattice's slice could not fit anywhere: a clear error, no output
  for (const char* ps : {"1e-30", "1e-12", "1e-6"}) {
    r = run("render --size-3d 16 --quadrature lattice --pixel-spacing " + std::string(ps) +
            " --size 4x4 -o " + path("x.nrrd"));
    EXPECT_EQ(r.status, 1) << ps << "\n" << r.output;
    EXPECT_TRUE(r.err.find("period") != std::string::npos ||
                r.err.find("memory") != std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(path("x.nrrd")));
    // The Gauss rule's nodes follow the image and the volume, not a period: it renders them
    r = run("render --size-3d 16 --pixel-spacing " + std::string(ps) + " --size 4x4 -q -o " +
            path("g.nrrd"));
    EXPECT_EQ(r.status, 0) << ps << "\n" << r.output;
    fs::remove(path("g.nrrd"));
  }
}

TEST_F(Cli, HugeAndTinyViewVectorsAreNormalised) {
  const Result ref = run("render --size-3d 16 --view-dir 1,0,0 -o " + path("ref.nrrd"));
  ASSERT_EQ(ref.status, 0) << ref.output;
  for (const char* v : {"1e308,0,0", "1e-320,0,0"}) {
    const Result r =
        run("render --size-3d 16 --view-dir " + std::string(v) + " -o " + path("v.nrrd"));
    ASSERT_EQ(r.status, 0) << v << "\n" << r.output;
    const Image a = io::read_image(path("v.nrrd")), b = io::read_image(path("ref.nrrd"));
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    for (std::size_t i = 0; i < a.pixels.size(); ++i) ASSERT_EQ(a.pixels[i], b.pixels[i]) << v;
  }
}
