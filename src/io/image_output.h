// Image output: PNG (windowed, 8 or 16 bit) and float32 line integrals via ITK, by extension.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "fvr/image.h"

namespace fvr::io {

struct OutputOptions {
  // PNG only. Window [lo, hi] of line-integral values mapped to black..white; empty = auto
  // (the 0.5 and 99.5 percentiles of the image).
  std::optional<std::pair<double, double>> window;
  bool invert = false;  // false: transmission look (dense = dark); true: dense = white
  int bit_depth = 8;    // 8 or 16
};

// True when the extension is one write_image() accepts: .png .nrrd .nhdr .mha .mhd .nii
// .nii.gz .tif .tiff
bool is_supported_image_extension(const std::string& path);

// The window auto mode would use: 0.5 and 99.5 percentiles (hi > lo guaranteed).
std::pair<double, double> auto_window(const Image& img);

// Writes the image by extension. PNG: windowed to 8 or 16 bits. Others: float32 line
// integrals in world units, pixel spacing recorded, image centre at plane coordinate (0, 0).
// Written atomically (see write_atomically). Throws fvr::Error naming the path on failure.
void write_image(const Image& img, const std::string& path, const OutputOptions& opt);

// Reads back a 2-D image as float (tests and tools).
Image read_image(const std::string& path);

}  // namespace fvr::io
