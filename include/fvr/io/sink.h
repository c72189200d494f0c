// The sink of the pipeline (source -> renderer -> sink): rendered views written as image files
// by extension — a windowed PNG (8 or 16 bit, grey or RGB) or float32 line integrals (.nrrd
// .nhdr .mha .mhd .nii .nii.gz .tif) — one file, or numbered frames of an orbit.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "fvr/image.h"
#include "fvr/io/image_output.h"

namespace fvr::io {

// True when the pattern has exactly one printf-style integer field ("out_%03d.png"), "%%"
// aside.
bool has_frame_field(const std::string& pattern);

// The pattern with its frame field filled in; fvr::UsageError unless has_frame_field.
std::string frame_path(const std::string& pattern, int index);

// Throws fvr::Error when an image has NaN or infinite pixels (nothing is written then).
void check_finite(const Image& image);

class ImageSink {
 public:
  // `path`: the file, or with frames > 0 a pattern numbering frames 0 .. frames - 1. Checks
  // every path before anything is rendered: fvr::UsageError for a pattern without its frame
  // field, an unsupported extension or a protected input (protect_inputs before this);
  // fvr::Error for a missing or unwritable folder.
  ImageSink(std::string path, const OutputOptions& options, int frames = 0);

  // Where view `index` goes.
  std::string path(std::size_t index) const;
  const std::string& target() const { return path_; }

  // Writes view `index`: one channel with write_image, three (red, green, blue) with
  // write_colour_image. fvr::Error for non-finite pixels (nothing written) or a failed write.
  // A frame sequence's PNGs share the first frame written's auto window unless the options
  // ask for a window or for each frame's own.
  void write(std::size_t index, std::vector<Image> channels) const;

 private:
  struct SequenceWindow;  // a frame sequence's auto window, set by its first frame
  std::string path_;
  OutputOptions options_;
  int frames_;
  std::shared_ptr<SequenceWindow> window_;
};

}  // namespace fvr::io
