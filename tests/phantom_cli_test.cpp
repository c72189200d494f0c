// fvr phantom through the binary: the file holds make_phantom voxel for voxel, bad input exits
// with a usage error and writes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_support.h"
#include "fvr/io/volume_io.h"
#include "fvr/phantom.h"
#include "fvr/volume.h"

namespace {

constexpr std::size_t kGiB = std::size_t{1} << 30;

class PhantomCli : public fvr::testing::CliTest {};

TEST_F(PhantomCli, WritesTheBuiltInPhantomVoxelForVoxel) {
  for (const std::string name : {"shepp-logan", "blobs"}) {
    const std::string out = path(name + ".nrrd");
    const auto r = run("phantom " + name + " --size-3d 33 -q -o " + out);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(r.output.empty()) << r.output;
    const fvr::Volume written = fvr::io::read_volume(out, kGiB);
    const fvr::Volume truth = fvr::make_phantom(name, 33);
    ASSERT_EQ(written.size, truth.size);
    EXPECT_EQ(written.spacing.x, truth.spacing.x);
    EXPECT_EQ(written.origin.x, truth.origin.x);
    EXPECT_EQ(written.origin.z, truth.origin.z);
    ASSERT_EQ(written.data.size(), truth.data.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < truth.data.size(); ++i) differ += written.data[i] != truth.data[i];
    EXPECT_EQ(differ, 0u) << name;
  }
}

TEST_F(PhantomCli, BadInputIsAUsageErrorAndWritesNothing) {
  const std::string out = path("p.nrrd");
  const auto name = run("phantom cube --size-3d 16 -o " + out);
  EXPECT_EQ(name.status, 2) << name.output;
  EXPECT_NE(name.err.find("unknown phantom 'cube'"), std::string::npos) << name.err;
  const auto size = run("phantom shepp-logan --size-3d 4 -o " + out);
  EXPECT_EQ(size.status, 2) << size.output;
  const auto format = run("phantom shepp-logan --size-3d 16 -o " + path("p.xyz"));
  EXPECT_EQ(format.status, 2) << format.output;
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().rfind(".std", 0), 0u)
        << "left " << entry.path().filename();
}

}  // namespace
