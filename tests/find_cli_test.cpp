// fvr find from the command line: JSON and table output, the map file, exit codes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include "cli_support.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>

#include "fvr/io/volume_io.h"
#include "test_volumes.h"

namespace fs = std::filesystem;
using namespace fvr;

namespace {

using fvr::testing::feature;

using Index3 = std::array<std::int64_t, 3>;

using Json = nlohmann::json;

using Result = fvr::testing::CommandResult;

class FindCli : public fvr::testing::CliTest {
 protected:
  const std::vector<Index3> planted = {{18, 16, 14}, {1, 25, 20}, {38, 2, 1}};
  const Vec3 spacing{0.8, 1.1, 1.5}, origin{-20, 10, 5};

  void SetUp() override {
    CliTest::SetUp();
    // A noise volume with the template planted at known voxels
    const Volume p = feature({7, 9, 6});
    Volume v({40, 36, 32}, spacing, origin);
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0, 0.03);
    for (float& x : v.data) x = static_cast<float>(g(rng));
    for (const Index3& c : planted)
      for (std::int64_t k = 0; k < p.size[2]; ++k)
        for (std::int64_t j = 0; j < p.size[1]; ++j)
          for (std::int64_t i = 0; i < p.size[0]; ++i) {
            const std::int64_t x = c[0] + i - 3, y = c[1] + j - 4, z = c[2] + k - 3;
            if (x >= 0 && y >= 0 && z >= 0 && x < 40 && y < 36 && z < 32)
              v.at(x, y, z) += p.at(i, j, k);
          }
    io::write_volume(v, path("vol.nrrd"));
    io::write_volume(p, path("tpl.nrrd"));
  }
  std::string inputs() const { return path("vol.nrrd") + " " + path("tpl.nrrd"); }
};

#define EXPECT_IN(text, part) EXPECT_NE((text).find(part), std::string::npos) << (text)

}  // namespace

TEST_F(FindCli, JsonListsThePlantedPeaks) {
  const Result r = run("find " + inputs() + " --normalized --json --top 10");
  ASSERT_EQ(r.status, 0) << r.err;
  const Json doc = Json::parse(r.out);  // the whole output, nothing after the object
  ASSERT_TRUE(doc.is_object());
  ASSERT_EQ(doc.size(), 1u);
  const Json& peaks = doc.at("peaks");
  ASSERT_TRUE(peaks.is_array());
  ASSERT_EQ(peaks.size(), planted.size()) << r.out;  // nothing else above 0.5
  std::set<Index3> found;
  for (const Json& o : peaks) {
    ASSERT_TRUE(o.is_object());
    ASSERT_EQ(o.size(), 3u);
    const Json& index = o.at("index");
    const Json& world = o.at("world");
    ASSERT_TRUE(index.is_array() && world.is_array());
    ASSERT_EQ(index.size(), 3u);
    ASSERT_EQ(world.size(), 3u);
    ASSERT_TRUE(o.at("score").is_number());
    EXPECT_GT(o.at("score").get<double>(), 0.9);
    Index3 at{};
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(index[a].is_number_integer());
      at[a] = index[a].get<std::int64_t>();
      EXPECT_NEAR(world[a].get<double>(), origin[a] + spacing[a] * at[a], 1e-7);
    }
    found.insert(at);
  }
  EXPECT_EQ(found, std::set<Index3>(planted.begin(), planted.end()));
}

TEST_F(FindCli, TableByDefault) {
  const Result r = run("find " + inputs() + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(r.out);
  std::string header, line;
  std::getline(lines, header);
  EXPECT_IN(header, "rank");
  EXPECT_IN(header, "score");
  int rows = 0;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    int rank = 0;
    long long i, j, k;
    double x, y, z, score;
    ASSERT_TRUE(fields >> rank >> i >> j >> k >> x >> y >> z >> score) << line;
    EXPECT_EQ(rank, ++rows);
  }
  EXPECT_EQ(rows, 5);  // --top 5, no threshold without --normalized
  EXPECT_IN(r.err, "5 peaks");
}

TEST_F(FindCli, MapIsWrittenWithTheVolumeGeometry) {
  const Result r =
      run("find " + inputs() + " --normalized --top 1 --json -q --map " + path("map.nrrd"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const Volume map = io::read_volume(path("map.nrrd"), 1u << 30);
  EXPECT_EQ(map.size, (Index3{40, 36, 32}));
  EXPECT_NEAR(map.spacing.y, spacing.y, 1e-9);
  EXPECT_NEAR(map.origin.x, origin.x, 1e-9);
  // The best voxel of the map file is the reported peak
  const Json doc = Json::parse(r.out);
  const Json& peak = doc.at("peaks").at(0);
  const Json& index = peak.at("index");
  const float best = *std::max_element(map.data.begin(), map.data.end());
  EXPECT_EQ(map.at(index[0].get<std::int64_t>(), index[1].get<std::int64_t>(),
                   index[2].get<std::int64_t>()),
            best);
  EXPECT_NEAR(best, peak.at("score").get<double>(), 1e-6);
}

TEST_F(FindCli, MissingTemplateIsARuntimeError) {
  const Result r =
      run("find " + path("vol.nrrd") + " " + path("nope.nrrd") + " --map " + path("m.nrrd"));
  EXPECT_EQ(r.status, 1);
  EXPECT_IN(r.err, path("nope.nrrd"));
  EXPECT_FALSE(fs::exists(path("m.nrrd")));
}

TEST_F(FindCli, BadFlagsAreUsageErrors) {
  for (const std::string flags : {"--top 0", "--top x", "--threshold abc", "--threshold nan",
                                  "--threads -1", "--map out.png"}) {
    const Result r = run("find " + inputs() + " " + flags);
    EXPECT_EQ(r.status, 2) << flags << ": " << r.err;
    EXPECT_IN(r.err, "error");
  }
  // A template larger than the volume
  const Result r = run("find " + path("tpl.nrrd") + " " + path("vol.nrrd"));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_IN(r.err, "larger than the volume");
}
