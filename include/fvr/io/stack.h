// Projection stacks: a list of same-size images as one float32 W x H x V file
// (docs/conventions.md, "Stacks and view lists"): x = column, y = row with row 0 at the top, z =
// view;
// spacing (ps, ps, 1), origin 0.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "fvr/image.h"

namespace fvr::io {

// The extensions a stack may have: .nrrd .nhdr .mha .mhd .nii .nii.gz .mrc .mrcs .map .rec
// .tif .tiff
bool is_stack_extension(const std::string& path);

// What a stack file holds, from its header: image size, views, pixel spacing.
struct StackInfo {
  int width = 0, height = 0, views = 0;
  double pixel_spacing = 1;
};

// Checks a stack path before any work: fvr::UsageError for an unsupported extension or a
// protected input, fvr::Error for a missing or unwritable folder.
void check_stack_output(const std::string& path);

// Writes the images as one stack, atomically (no partial file on failure). fvr::UsageError for
// no images or images of different sizes or pixel spacings; fvr::Error naming the count of
// NaN or infinite pixels (nothing written) or a failed write.
void write_stack(const std::vector<Image>& images, const std::string& path);

// A stack filled image by image as a render's views arrive, in one W x H x V buffer (huge
// pages, nothing but it kept), then written as write_stack writes it.
class StackBuffer {
 public:
  // fvr::UsageError for an empty image size or no views; fvr::Error when the buffer does not
  // fit in the memory available, before allocating it.
  StackBuffer(int width, int height, double pixel_spacing, std::size_t views);
  StackBuffer(StackBuffer&&) noexcept = default;
  StackBuffer& operator=(StackBuffer&&) noexcept = default;

  // Image `view` of the stack: fvr::UsageError for a view out of range or an image of another
  // size or pixel spacing; fvr::Error naming the count of NaN or infinite pixels (not kept).
  void set(std::size_t view, const Image& image);

  // Writes the stack to `path`, atomically: fvr::UsageError unless every view was set, and as
  // check_stack_output refuses.
  void write(const std::string& path) const;

 private:
  struct Free {
    void operator()(float* p) const;
  };
  int width_, height_;
  double pixel_spacing_;
  std::size_t views_;
  std::vector<bool> set_;
  std::unique_ptr<float[], Free> data_;
};

// The header of a stack file: fvr::Error for a missing or unreadable file, one that is not a
// scalar 2-D or 3-D image, or unequal x and y spacing.
StackInfo read_stack_info(const std::string& path);

// Reads a stack into its images (each with the file's x spacing as its pixel spacing). Refuses,
// with fvr::Error, what read_stack_info refuses, a stack larger than `max_bytes` of float32
// (before allocating) and NaN or infinite pixels (with their count).
std::vector<Image> read_stack(const std::string& path, std::size_t max_bytes);

}  // namespace fvr::io
