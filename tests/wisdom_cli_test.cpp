// The FFTW wisdom cache through the binary: `--plan measure` keeps what it measured, a later
// run plans from it, the images are the same to rounding; a corrupt cache is ignored, then
// replaced with a warning, concurrent writers take turns and keep each other's plans, an
// unwritable cache only warns, and runs that measure nothing never write.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_support.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"

namespace fs = std::filesystem;

namespace {

using Result = fvr::testing::CommandResult;

class WisdomCli : public fvr::testing::CliTest {
 protected:
  std::string cache() const { return path("cache"); }
  // fvr ARGS with the cache folder `dir`
  Result with_cache(const std::string& dir, const std::string& args) const {
    return run_program("FVR_CACHE_DIR=" + dir + " " + FVR_BINARY, args);
  }
  // How bench planned the 3-D transform of an N^3 phantom ("measured", "wisdom", "estimated")
  std::string bench_plan(int n, const std::string& extra = "", std::string* err = nullptr) const {
    const Result r = with_cache(cache(), "bench --phantom blobs --size-3d " + std::to_string(n) +
                                             " --views 2 --raysum-views 1 --json " + extra);
    EXPECT_EQ(r.status, 0) << r.output;
    if (err) *err = r.err;
    const auto last = r.out.substr(r.out.rfind('{'));
    return nlohmann::json::parse(last)["fftw_plan"];
  }
  bool leftovers() const {
    for (const auto& e : fs::directory_iterator(cache()))
      if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
    return false;
  }
};

TEST_F(WisdomCli, MeasuredPlansAreKeptAndUsed) {
  EXPECT_EQ(bench_plan(36), "estimated");
  EXPECT_FALSE(fs::exists(cache())) << "a run that measured nothing wrote the cache";
  EXPECT_EQ(bench_plan(36, "--plan measure"), "measured");
  EXPECT_TRUE(fs::exists(cache() + "/fftwf.wisdom"));
  EXPECT_FALSE(leftovers());
  EXPECT_EQ(bench_plan(36), "wisdom");
  EXPECT_EQ(bench_plan(36, "--plan measure"), "wisdom");  // nothing left to measure
  EXPECT_EQ(bench_plan(38), "estimated");                 // another size

  // The same image, to rounding, from a measured plan and an estimated one
  const std::string view = " render --phantom blobs --size-3d 36 --view-dir 1,2,3 -q -o ";
  ASSERT_EQ(with_cache(cache(), view + path("a.nrrd")).status, 0);
  ASSERT_EQ(with_cache(path("none"), view + path("b.nrrd")).status, 0);
  const fvr::Image a = fvr::io::read_image(path("a.nrrd")), b = fvr::io::read_image(path("b.nrrd"));
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  double diff = 0, peak = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    diff = std::max(diff, std::abs(double(a.pixels[i]) - b.pixels[i]));
    peak = std::max(peak, std::abs(double(b.pixels[i])));
  }
  EXPECT_LE(diff, 1e-5 * peak);
}

TEST_F(WisdomCli, ACorruptCacheIsIgnoredAndReplaced) {
  fs::create_directories(cache());
  std::ofstream(cache() + "/fftwf.wisdom") << "(fftw-3 not wisdom at all";
  std::string err;
  EXPECT_EQ(bench_plan(36, "", &err), "estimated");  // ignored, quietly
  EXPECT_EQ(err.find("wisdom"), std::string::npos) << err;
  EXPECT_EQ(bench_plan(36, "--plan measure", &err), "measured");
  EXPECT_NE(err.find("replacing"), std::string::npos) << err;
  EXPECT_EQ(bench_plan(36, "", &err), "wisdom");
  EXPECT_EQ(err.find("wisdom"), std::string::npos) << err;
}

TEST_F(WisdomCli, ConcurrentWritersKeepEachOthersPlans) {
  const std::string run_one = "FVR_CACHE_DIR=" + cache() + " " + FVR_BINARY +
                              " bench --phantom blobs --views 2 --raysum-views 1 --plan measure";
  const Result r = run_program("sh", "-c '(" + run_one + " --size-3d 36 > /dev/null & " + run_one +
                                         " --size-3d 40 > /dev/null & wait)'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(leftovers());
  // The writers took turns: each merged the other's plans
  EXPECT_EQ(bench_plan(36), "wisdom");
  EXPECT_EQ(bench_plan(40), "wisdom");
}

TEST_F(WisdomCli, AnUnwritableCacheOnlyWarns) {
  const Result r =
      with_cache("/proc/fvr-cache",
                 "render --phantom blobs --size-3d 32 --plan measure -q -o " + path("x.nrrd"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.err.find("could not save"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(path("x.nrrd")));
}

}  // namespace
