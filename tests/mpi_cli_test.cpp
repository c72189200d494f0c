// fvr render under mpiexec (2 to 4 ranks, oversubscribed): its images equal the single process's
// to 1e-6 of their peak on odd, anisotropic grids, oblique views, both precisions and orbits;
// a rank that cannot allocate its slab ends every rank with the error and no output.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <zlib.h>

#include "cli_support.h"

namespace fvr::testing {
namespace {

class MpiCli : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    for (const char* v : {"OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM",
                          "OMPI_MCA_mpi_yield_when_idle", "OMPI_MCA_rmaps_base_oversubscribe"})
      setenv(v, "1", 1);
  }
  CommandResult mpirun(int ranks, const std::string& args) const {
    return run_program(FVR_MPIEXEC, "-np " + std::to_string(ranks) + " --oversubscribe " +
                                        FVR_BINARY + " " + args);
  }
  // A raw float NRRD of random voxels: an odd, anisotropic grid.
  std::string noise_volume(const std::string& name) const {
    const std::string p = path(name);
    std::ofstream f(p, std::ios::binary);
    f << "NRRD0004\ntype: float\ndimension: 3\nsizes: 13 10 17\nspacings: 0.8 1.3 0.6\n"
         "endian: little\nencoding: raw\n\n";
    std::mt19937 gen(7);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 13 * 10 * 17; ++i) {
      const float x = u(gen);
      f.write(reinterpret_cast<const char*>(&x), sizeof x);
    }
    return p;
  }
  // The same voxels as a MetaImage (.mhd + .raw, a format whose planes ITK reads alone), one
  // voxel NaN when asked.
  std::string noise_metaimage(const std::string& name, bool nan_voxel = false) const {
    const std::string p = path(name + ".mhd");
    std::ofstream h(p);
    h << "ObjectType = Image\nNDims = 3\nDimSize = 13 10 17\nElementSpacing = 0.8 1.3 0.6\n"
         "ElementType = MET_FLOAT\nElementByteOrderMSB = False\nElementDataFile = "
      << name << ".raw\n";
    std::ofstream f(path(name + ".raw"), std::ios::binary);
    std::mt19937 gen(7);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 13 * 10 * 17; ++i) {
      const float x = nan_voxel && i == 1234 ? NAN : u(gen);
      f.write(reinterpret_cast<const char*>(&x), sizeof x);
    }
    return p;
  }
  // Float pixels of a raw NRRD image fvr wrote.
  static std::vector<float> pixels(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::string all((std::istreambuf_iterator<char>(f)), {});
    const auto at = all.find("\n\n");
    EXPECT_NE(at, std::string::npos) << p;
    std::vector<float> px((all.size() - at - 2) / sizeof(float));
    std::memcpy(px.data(), all.data() + at + 2, px.size() * sizeof(float));
    return px;
  }
  static double relative_difference(const std::vector<float>& a, const std::vector<float>& b) {
    EXPECT_EQ(a.size(), b.size());
    double peak = 0, diff = 0;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      peak = std::max(peak, std::abs(double(b[i])));
      diff = std::max(diff, std::abs(double(a[i]) - b[i]));
    }
    return diff / peak;
  }
};

TEST_F(MpiCli, ImagesEqualTheSingleProcessRender) {
  const std::string vol = noise_volume("v.nrrd");
  for (const char* precision : {"float", "double"}) {
    // (the Gauss rule in double, the lattice in float)
    const std::string flags = std::string(" --view-dir 0.3,0.8,-0.5 --up 0,0.5,0.8 --size 31x23 ") +
                              "--precision " + precision +
                              (std::string(precision) == "float" ? " --quadrature lattice" : "") +
                              " --threads 1 -q -o ";
    const auto one = run("render " + vol + flags + path("one.nrrd"));
    ASSERT_EQ(one.status, 0) << one.output;
    for (int ranks : {2, 3, 4}) {
      const std::string out = path("ranks" + std::to_string(ranks) + ".nrrd");
      const auto r = mpirun(ranks, "render " + vol + flags + out);
      ASSERT_EQ(r.status, 0) << r.output;
      EXPECT_LE(relative_difference(pixels(out), pixels(path("one.nrrd"))), 1e-6)
          << ranks << " ranks, " << precision;
    }
  }
}

TEST_F(MpiCli, OrbitFramesAndStacksEqualTheSingleProcessOnes) {
  const std::string vol = noise_volume("v.nrrd");
  const std::string flags = " --orbit 4 --elevation 20 --size 24x24 --threads 1 -q -o ";
  ASSERT_EQ(run("render " + vol + flags + path("s_%d.nrrd") + " --stack " + path("s.nrrd")).status,
            0);
  const auto r = mpirun(3, "render " + vol + flags + path("m_%d.nrrd") + " --stack " +
                               path("m.nrrd") + " --geometry " + path("views.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LE(relative_difference(pixels(path("m.nrrd")), pixels(path("s.nrrd"))), 1e-6) << "stack";
  EXPECT_TRUE(std::filesystem::exists(path("views.json")));
  for (int i = 0; i < 4; ++i)
    EXPECT_LE(relative_difference(pixels(path("m_" + std::to_string(i) + ".nrrd")),
                                  pixels(path("s_" + std::to_string(i) + ".nrrd"))),
              1e-6)
        << "frame " << i;
}

// The views of an orbit with their reductions pipelined (each under way while the next view is
// resampled) or blocking: the same frames as one process's. On one machine the default (auto)
// blocks, and the summary says which ran.
TEST_F(MpiCli, PipelinedReductionsEqualTheSingleProcessFrames) {
  const std::string vol = noise_volume("v.nrrd");
  const std::string flags = " --orbit 5 --elevation -15 --size 20x26 --threads 1 -o ";
  ASSERT_EQ(run("render " + vol + flags + path("s_%d.nrrd") + " -q").status, 0);
  for (const char* reduction : {"pipelined", "blocking", "auto"}) {
    const std::string prefix = std::string(reduction) + "_";
    const auto r =
        mpirun(2, "render " + vol + flags + path(prefix + "%d.nrrd") + " --reduction " + reduction);
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string expected = std::string(reduction) == "pipelined" ? "pipelined" : "blocking";
    EXPECT_NE(r.err.find("per view, " + expected + ")"), std::string::npos) << r.err;
    for (int i = 0; i < 5; ++i)
      EXPECT_LE(relative_difference(pixels(path(prefix + std::to_string(i) + ".nrrd")),
                                    pixels(path("s_" + std::to_string(i) + ".nrrd"))),
                1e-6)
          << reduction << ", frame " << i;
  }
  const auto bad = mpirun(2, "render " + vol + flags + path("x_%d.nrrd") + " --reduction eager");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(path("x_0.nrrd")));
}

TEST_F(MpiCli, SlabsReadByEveryRankEqualTheSingleProcessRender) {
  // MetaImage (ITK streams it) and a raw NRRD (its planes' bytes): each rank reads its own
  // planes; --hu applied to each slab as to the whole. A gzip NRRD is read by rank 0 and sent.
  const std::string gz = path("g.nrrd");
  {
    std::ifstream in(noise_volume("raw.nrrd"), std::ios::binary);
    std::string all((std::istreambuf_iterator<char>(in)), {});
    const auto at = all.find("encoding: raw\n\n");
    ASSERT_NE(at, std::string::npos);
    const std::string voxels = all.substr(at + 15);
    std::string packed(compressBound(voxels.size()) + 64, '\0');
    z_stream z{};
    ASSERT_EQ(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(voxels.data()));
    z.avail_in = static_cast<uInt>(voxels.size());
    z.next_out = reinterpret_cast<Bytef*>(packed.data());
    z.avail_out = static_cast<uInt>(packed.size());
    ASSERT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
    packed.resize(z.total_out);
    deflateEnd(&z);
    std::ofstream(gz, std::ios::binary) << all.substr(0, at) << "encoding: gzip\n\n" << packed;
  }
  for (const std::string& vol : {noise_metaimage("m"), path("raw.nrrd"), gz}) {
    const std::string flags =
        " --quadrature lattice --view-dir -0.6,0.5,0.6 --size 27x33 --hu --threads 1 -o ";
    ASSERT_EQ(run("render " + vol + flags + path("one.nrrd")).status, 0) << vol;
    const auto r = mpirun(3, "render " + vol + flags + path("three.nrrd"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(r.err.find("read in slabs") != std::string::npos, vol != gz) << r.err;
    EXPECT_LE(relative_difference(pixels(path("three.nrrd")), pixels(path("one.nrrd"))), 1e-6)
        << vol;
  }
}

TEST_F(MpiCli, NanVoxelsInAnySlabAreCountedAndReplacedOnRequest) {
  const std::string vol = noise_metaimage("n", true);
  const auto bad = mpirun(3, "render " + vol + " --threads 1 -o " + path("x.nrrd"));
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.err.find("1 NaN or infinite voxels; pass --nan-as"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(path("x.nrrd")));
  const std::string flags = " --quadrature lattice --nan-as 0 --size 20x20 --threads 1 -q -o ";
  ASSERT_EQ(run("render " + vol + flags + path("one.nrrd")).status, 0);
  const auto r = mpirun(2, "render " + vol + flags + path("two.nrrd"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LE(relative_difference(pixels(path("two.nrrd")), pixels(path("one.nrrd"))), 1e-6);
}

TEST_F(MpiCli, BenchRunsDistributed) {
  const auto r = mpirun(2,
                        "bench --phantom blobs --size-3d 32 --views 3 --raysum-views 1 --batch "
                        "--threads 1 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* field : {"\"ranks\": 2", "\"fourier_ms_median\"", "\"pipelined_views_per_s\"",
                            "\"reduced_mb_per_view\"", "\"slab_mb_max\"", "\"ratio\""})
    EXPECT_NE(r.out.find(field), std::string::npos) << field << " in " << r.out;
  // one JSON line, from rank 0 alone
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

TEST_F(MpiCli, ARankThatCannotAllocateEndsEveryRank) {
  const std::string vol = noise_volume("v.nrrd");
  const std::string out = path("x.nrrd");
  // Rank 0 has memory; ranks 1 and 2 are held to 1 KiB
  const std::string render = std::string(FVR_BINARY) + " render " + vol + " --threads 1 -o " + out;
  const auto r = run_program(
      FVR_MPIEXEC, "--oversubscribe -np 1 " + render + " : -np 2 " + render + " --memory-limit 1K");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.err.find("fvr: error: rank 1:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("slab"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(MpiCli, OneRanksOwnErrorEndsEveryRank) {
  // Rank 1 runs in a folder without out/: its check of the output fails on it alone, before
  // any distributed step, while rank 0 goes on; both end with rank 1's error
  const std::string vol = noise_volume("v.nrrd");
  std::filesystem::create_directories(path("a/out"));
  std::filesystem::create_directories(path("b"));
  const std::string render =
      std::string(FVR_BINARY) + " render " + vol + " --threads 1 -o out/x.png";
  const auto r =
      run_program(FVR_MPIEXEC, "--oversubscribe -np 1 -wdir " + path("a") + " " + render +
                                   " : -np 1 -wdir " + path("b") + " " + render);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.err.find("fvr: error: rank 1: "), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("a/out/x.png")));
}

TEST_F(MpiCli, RanksGivenDifferentArgumentsAreRefused) {
  const std::string vol = noise_volume("v.nrrd");
  const std::string render = std::string(FVR_BINARY) + " render " + vol + " -o " + path("x.png");
  const auto r = run_program(
      FVR_MPIEXEC, "--oversubscribe -np 1 " + render + " : -np 1 " + render + " --size 20x20");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.err.find("different arguments"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("x.png")));
}

TEST_F(MpiCli, WhatRunsOnOneProcessIsRefused) {
  const std::string vol = noise_volume("v.nrrd");
  const std::vector<std::string> cases = {
      "render V --transform hartley",     "render V --method raysum",
      "render V --energy-threshold 0.01", "render V --background auto",
      "render V --colormap hot",          "info V"};
  for (std::string args : cases) {
    args.replace(args.find('V'), 1, vol);
    const auto r = mpirun(2, args + " -o " + path("x.png"));
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.err.find("fvr: error:"), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(path("x.png"))) << args;
  }
}

}  // namespace
}  // namespace fvr::testing
