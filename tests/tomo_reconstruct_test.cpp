// fvr reconstruct through the binary: a blob volume rendered from many views and rebuilt, its
// error measured against the true volume; the --json iteration lines.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.h"
#include "fvr/io/volume_io.h"
#include "fvr/phantom.h"
#include "fvr/volume.h"

namespace fs = std::filesystem;
using fvr::Volume;

namespace {

using Result = fvr::testing::CommandResult;

constexpr std::size_t kGiB = std::size_t{1} << 30;

// |a - b| / |b| over the voxels.
double relative_l2(const Volume& a, const Volume& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < b.data.size(); ++i) {
    num += (double(a.data[i]) - b.data[i]) * (double(a.data[i]) - b.data[i]);
    den += double(b.data[i]) * b.data[i];
  }
  return std::sqrt(num / den);
}

class ReconstructCli : public fvr::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    // The truth: band-limited blobs; 60 views over the whole sphere.
    const fvr::VolumeGeometry grid{{32, 32, 32}, {1, 1, 1}, {0, 0, 0}, {}};
    truth_ = fvr::sample_blobs(fvr::random_blobs(grid, 4, 3, true), grid);
    fvr::io::write_volume(truth_, path("truth.nrrd"));
    const Result r = run("render -q " + path("truth.nrrd") + " --random-views 60 --seed 2 " +
                         "--stack " + path("s.nrrd") + " --geometry " + path("v.json"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  Result reconstruct(const std::string& args) const {
    return run("reconstruct -q " + path("s.nrrd") + " --geometry " + path("v.json") + " --like " +
               path("truth.nrrd") + " -o " + path("rec.nrrd") + " " + args);
  }
  Volume result() const { return fvr::io::read_volume(path("rec.nrrd"), kGiB); }
  Volume truth_;
};

TEST_F(ReconstructCli, ConjugateGradientsReportEachIterationAndApproachTheTruth) {
  const Result r = reconstruct("--method cg --iterations 10 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(r.out);
  std::vector<nlohmann::json> records;
  for (std::string line; std::getline(lines, line);) records.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(records.size(), 11u) << r.out;
  double previous = INFINITY;
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(records[i]["iteration"], i + 1);
    const double residual = records[i]["residual"];
    // Conjugate gradients on the normal equations never raise |A x - y|.
    EXPECT_LE(residual, previous * (1 + 1e-6)) << "iteration " << i + 1;
    previous = residual;
  }
  EXPECT_EQ(records[10]["method"], "cg");
  EXPECT_EQ(records[10]["iterations"], 10);
  EXPECT_EQ(records[10]["views"], 60);
  EXPECT_EQ(records[10]["preconditioned"], true);
  EXPECT_LT(previous, 0.01);
  const double error = relative_l2(result(), truth_);
  std::printf("cg, 10 iterations: residual %.3g, relative L2 error %.3g\n", previous, error);
  EXPECT_LT(error, 0.03);
  // Plain CGLS when asked: the summary says so, and 10 iterations get less far
  const Result plain = reconstruct("--method cg --iterations 10 --no-precondition --json");
  ASSERT_EQ(plain.status, 0) << plain.output;
  const std::string last = plain.out.substr(plain.out.rfind('{'));
  EXPECT_EQ(nlohmann::json::parse(last)["preconditioned"], false) << last;
  const double plain_error = relative_l2(result(), truth_);
  std::printf("cg --no-precondition, 10 iterations: relative L2 error %.3g\n", plain_error);
  EXPECT_LT(error, 0.5 * plain_error);
}

TEST_F(ReconstructCli, NonNegativeStepsKeepTheVolumeNonNegative) {
  const Result r = reconstruct("--method cg --iterations 5 --nonneg");
  ASSERT_EQ(r.status, 0) << r.output;
  const Volume rec = result();
  EXPECT_GE(*std::min_element(rec.data.begin(), rec.data.end()), 0.f);
  const double error = relative_l2(rec, truth_);
  std::printf("cg --nonneg, 5 iterations: relative L2 error %.3g\n", error);
  EXPECT_LT(error, 0.05);
}

TEST_F(ReconstructCli, DirectFourierReconstructionInOnePass) {
  const Result r = reconstruct("--method fourier");
  ASSERT_EQ(r.status, 0) << r.output;
  const double error = relative_l2(result(), truth_);
  std::printf("fourier: relative L2 error %.3g\n", error);
  EXPECT_LT(error, 0.15);
}

// A tilt series about z with rows on the voxel planes goes plane by plane (the --json summary
// and the message say so), --gridding 3d through the spectrum; both near the truth.
TEST_F(ReconstructCli, TiltSeriesGoPlaneByPlaneUnlessAsked) {
  const Result render = run("render -q " + path("truth.nrrd") +
                            " --tilt-axis 0,0,1 --orbit 90 --arc 180 --size 48x32 --stack " +
                            path("t.nrrd") + " --geometry " + path("t.json"));
  ASSERT_EQ(render.status, 0) << render.output;
  const auto fourier = [&](const std::string& extra) {
    return run("reconstruct " + path("t.nrrd") + " --geometry " + path("t.json") + " --like " +
               path("truth.nrrd") + " -o " + path("rec.nrrd") + " --method fourier --json " +
               extra);
  };
  const Result planes = fourier("");
  ASSERT_EQ(planes.status, 0) << planes.output;
  EXPECT_EQ(nlohmann::json::parse(planes.out)["gridding"], "planes about z") << planes.out;
  EXPECT_NE(planes.err.find("planes about z"), std::string::npos) << planes.err;
  const double e_planes = relative_l2(result(), truth_);
  const Result volume = fourier("--gridding 3d");
  ASSERT_EQ(volume.status, 0) << volume.output;
  EXPECT_EQ(nlohmann::json::parse(volume.out)["gridding"], "3-D") << volume.out;
  const double e_volume = relative_l2(result(), truth_);
  std::printf("tilt series, fourier: relative L2 error %.3g plane by plane, %.3g in 3-D\n",
              e_planes, e_volume);
  EXPECT_LT(e_planes, 5e-3);
  EXPECT_LT(e_volume, 1e-2);
  EXPECT_EQ(fourier("--gridding 2d").status, 2);
}

}  // namespace
