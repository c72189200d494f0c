// Image output: PNG (windowed, 8 or 16 bit) and float32 line integrals via ITK, by extension.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fvr/image.h"

namespace fvr::io {

// zlib's effort on a PNG: `small` its default level with libpng's adaptive filters, `fast`
// unfiltered rows at a low level (libpng's own fast setting), larger files in a fraction of the
// time, for frame sequences.
enum class PngCompression { small, fast };

struct OutputOptions {
  // PNG only. Window [lo, hi] of line-integral values mapped to black..white; empty = auto
  // (the 0.5 and 99.5 percentiles of the image).
  std::optional<std::pair<double, double>> window;
  bool invert = false;  // false: transmission look (dense = dark); true: dense = white
  int bit_depth = 8;    // 8 or 16
  PngCompression png_compression = PngCompression::small;
  // A frame sequence's auto window: the first frame's for every frame (one set of grey levels
  // for an orbit), or each frame's own.
  bool window_per_frame = false;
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

// Writes a colour image, channels red, green, blue, by extension. PNG: 8 or 16 bit RGB, the
// three channels windowed alike (one window: opt.window, or the 0.5 and 99.5 percentiles of
// all three channels' pixels together) and mapped like write_image's grey levels. Others
// (.nrrd .nhdr .mha .mhd .nii .nii.gz .tif .tiff): the float32 channels as a 3-component image
// with write_image's geometry. The three images must have the same size. Written atomically;
// throws fvr::UsageError for an unsupported extension, fvr::Error naming the path on failure.
void write_colour_image(const std::array<Image, 3>& rgb, const std::string& path,
                        const OutputOptions& opt);

// The auto window of a colour image: 0.5 and 99.5 percentiles of all three channels' pixels.
std::pair<double, double> auto_window(const std::array<Image, 3>& rgb);

// The 8-bit grey levels a PNG of the image would hold (row 0 first) for a window and invert.
std::vector<std::uint8_t> grey8(const Image& img, std::pair<double, double> window, bool invert);

// The same at 16 bits (0 to 65535).
std::vector<std::uint16_t> grey16(const Image& img, std::pair<double, double> window, bool invert);

// The PNG file write_image writes for the image, window and invert, in memory: grey, 8 or 16
// bit (bit_depth), the levels of grey8 or grey16. Throws fvr::UsageError for another bit depth,
// an empty or inconsistent image or an empty window; fvr::Error if libpng fails.
std::string encode_png(const Image& img, std::pair<double, double> window, bool invert,
                       int bit_depth = 8, PngCompression compression = PngCompression::small);

}  // namespace fvr::io
