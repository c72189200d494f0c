// Projection stacks: a list of same-size images as one float32 W x H x V file (CONVENTIONS.md,
// "Projection stacks and view lists"): x = column, y = row with row 0 at the top, z = view;
// spacing (ps, ps, 1), origin 0.
#pragma once

#include <cstddef>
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

// The header of a stack file: fvr::Error for a missing or unreadable file, one that is not a
// scalar 2-D or 3-D image, or unequal x and y spacing.
StackInfo read_stack_info(const std::string& path);

// Reads a stack into its images (each with the file's x spacing as its pixel spacing). Refuses,
// with fvr::Error, what read_stack_info refuses, a stack larger than `max_bytes` of float32
// (before allocating) and NaN or infinite pixels (with their count).
std::vector<Image> read_stack(const std::string& path, std::size_t max_bytes);

}  // namespace fvr::io
