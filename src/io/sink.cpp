// The pipeline's sink: paths checked up front, each view's channels written by extension.
#include "fvr/io/sink.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <regex>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"

namespace fvr::io {

namespace {

void check_output(const std::string& path) {
  check_not_an_input(path);
  if (!is_supported_image_extension(path))
    throw UsageError("output '" + path +
                     "': unsupported extension (use .png .nrrd .nhdr .mha .mhd .nii .nii.gz .tif)");
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
  if (access(parent.empty() ? "." : parent.c_str(), W_OK) != 0)
    throw Error("cannot write '" + path + "': folder is not writable");
}

}  // namespace

bool has_frame_field(const std::string& pattern) {
  static const std::regex field("%0?[0-9]*d");
  const std::string without_literal = std::regex_replace(pattern, std::regex("%%"), "");
  const auto n =
      std::distance(std::sregex_iterator(without_literal.begin(), without_literal.end(), field),
                    std::sregex_iterator());
  const auto percents = std::count(without_literal.begin(), without_literal.end(), '%');
  return n == 1 && percents == 1;
}

std::string frame_path(const std::string& pattern, int index) {
  if (!has_frame_field(pattern))
    throw UsageError("output '" + pattern +
                     "' needs one frame-number field such as %03d to number the views");
  char buf[4096];
  std::snprintf(buf, sizeof buf, pattern.c_str(), index);
  return buf;
}

void check_finite(const Image& image) {
  long bad = 0;
  for (float p : image.pixels) bad += !std::isfinite(p);
  if (bad > 0)
    throw Error("the image has " + std::to_string(bad) +
                " NaN or infinite pixels; nothing was written");
}

struct ImageSink::SequenceWindow {
  std::mutex mutex;
  std::optional<std::pair<double, double>> window;
};

ImageSink::ImageSink(std::string path, const OutputOptions& options, int frames)
    : path_(std::move(path)),
      options_(options),
      frames_(std::max(0, frames)),
      window_(std::make_shared<SequenceWindow>()) {
  if (frames_ > 0) frame_path(path_, 0);  // throws without a frame field
  for (int i = 0; i < std::max(1, frames_); ++i) check_output(this->path(i));
}

std::string ImageSink::path(std::size_t index) const {
  return frames_ > 0 ? frame_path(path_, static_cast<int>(index)) : path_;
}

void ImageSink::write(std::size_t index, std::vector<Image> channels) const {
  for (const Image& c : channels) check_finite(c);
  if (channels.size() != 1 && channels.size() != 3)
    throw UsageError("an image has one channel or three, not " + std::to_string(channels.size()));
  OutputOptions o = options_;
  if (frames_ > 0 && !o.window && !o.window_per_frame) {
    std::lock_guard lock(window_->mutex);
    if (!window_->window)
      window_->window =
          channels.size() == 1
              ? auto_window(channels[0])
              : auto_window(std::array<Image, 3>{channels[0], channels[1], channels[2]});
    o.window = window_->window;
  }
  if (channels.size() == 1) return write_image(channels[0], path(index), o);
  write_colour_image({std::move(channels[0]), std::move(channels[1]), std::move(channels[2])},
                     path(index), o);
}

}  // namespace fvr::io
