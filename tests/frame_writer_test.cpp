// The render command's frame writer: frames written in order on a thread of their own, every
// one of them, and after a failed write nothing more, the failure reported to the renderer.
#include "cli/frame_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "fvr/error.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "temp_dir.h"

using namespace fvr;

namespace {

std::vector<Image> frame(int value) {
  Image img(6, 4, 1);
  for (std::size_t p = 0; p < img.pixels.size(); ++p)
    img.pixels[p] = static_cast<float>(value * 100 + static_cast<int>(p));
  return {img};
}

}  // namespace

TEST(FrameWriter, WritesEveryFrameWhileTheCallerGoesOn) {
  const test_support::TempDir dir;
  const io::ImageSink sink(dir.file("f_%02d.nrrd"), {}, 20);
  cli::FrameWriter writer(sink, 2);
  for (int i = 0; i < 20; ++i) writer.push(i, frame(i));
  writer.finish();
  for (int i = 0; i < 20; ++i) {
    const Image back = io::read_image(sink.path(i));
    ASSERT_EQ(back.pixels.size(), 24u) << i;
    EXPECT_EQ(back.pixels[5], static_cast<float>(i * 100 + 5)) << i;
  }
}

// A render that fails after some views: the writer, destroyed on the way out, still writes the
// frames rendered before the failure.
TEST(FrameWriter, FramesQueuedBeforeAnErrorElsewhereAreWritten) {
  const test_support::TempDir dir;
  const io::ImageSink sink(dir.file("f_%02d.nrrd"), {}, 6);
  {
    cli::FrameWriter writer(sink, 6);
    for (int i = 0; i < 6; ++i) writer.push(i, frame(i));
  }
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(std::filesystem::exists(sink.path(i))) << i;
}

TEST(FrameWriter, AFailedWriteStopsTheFramesAndIsReported) {
  const test_support::TempDir dir;
  const io::ImageSink sink(dir.file("f_%02d.nrrd"), {}, 10);
  cli::FrameWriter writer(sink, 2);
  writer.push(0, frame(0));
  std::vector<Image> bad = frame(1);
  bad[0].pixels[3] = NAN;  // the sink refuses it: nothing written
  writer.push(1, bad);
  bool reported = false;
  for (int i = 2; i < 10 && !reported; ++i) {
    try {
      writer.push(i, frame(i));
    } catch (const Error& e) {
      reported = true;
      EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
    }
  }
  if (!reported) {
    EXPECT_THROW(writer.finish(), Error);
  }
  EXPECT_TRUE(std::filesystem::exists(sink.path(0)));
  for (int i = 1; i < 10; ++i) EXPECT_FALSE(std::filesystem::exists(sink.path(i))) << i;
}
