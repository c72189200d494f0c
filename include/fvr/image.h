// Image: a rendered projection, W x H float pixels, row 0 at the top.
#pragma once

#include <cstddef>
#include <vector>

namespace fvr {

struct Image {
  int width = 0;
  int height = 0;
  double pixel_spacing = 1;   // world units per pixel (square pixels)
  std::vector<float> pixels;  // row-major, row 0 at the top; value = line integral

  Image() = default;
  Image(int w, int h, double ps)
      : width(w), height(h), pixel_spacing(ps), pixels(static_cast<std::size_t>(w) * h, 0.f) {}
  float& at(int col, int row) { return pixels[static_cast<std::size_t>(row) * width + col]; }
  float at(int col, int row) const { return pixels[static_cast<std::size_t>(row) * width + col]; }
};

}  // namespace fvr
