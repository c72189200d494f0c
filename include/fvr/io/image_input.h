// Images read back: a 2-D image file (PNG, NRRD, MetaImage, NIfTI, TIFF; a 3-D file of one
// slice counts) as float pixels, or as three colour channels.
#pragma once

#include <array>
#include <string>

#include "fvr/image.h"

namespace fvr::io {

// Reads back a 2-D image as float (tests and tools).
Image read_image(const std::string& path);

// Reads back a 2-D 3-component image (RGB PNG, vector NRRD, ...) as three float channels
// (tests and tools). Throws fvr::Error for another number of components.
std::array<Image, 3> read_colour_image(const std::string& path);

}  // namespace fvr::io
