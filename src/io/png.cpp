// PNG encoding in memory with libpng: the windowed grey levels of grey8 (or grey16), no file.
#include <png.h>

#include <bit>
#include <csetjmp>
#include <cstdint>
#include <string>
#include <vector>

#include "fvr/error.h"
#include "fvr/io/image_output.h"

namespace fvr::io {

namespace {

// 8 bit: libpng's simplified API, straight into a buffer of the largest size it can need. It
// marks the samples as sRGB, which is what display grey levels are.
std::string encode_grey8(const std::vector<std::uint8_t>& grey, int width, int height,
                         PngCompression compression) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (compression == PngCompression::fast) image.flags |= PNG_IMAGE_FLAG_FAST;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = PNG_FORMAT_GRAY;
  std::string png(PNG_IMAGE_PNG_SIZE_MAX(image), '\0');
  png_alloc_size_t bytes = png.size();
  const int ok = png_image_write_to_memory(&image, png.data(), &bytes, 0, grey.data(), 0, nullptr);
  const std::string message = image.message;
  png_image_free(&image);
  if (!ok) throw Error("cannot encode the PNG: " + message);
  png.resize(bytes);
  return png;
}

// libpng's callbacks for encode_grey16: append to a string; errors jump back to the caller.
void append(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  try {
    out->append(reinterpret_cast<const char*>(data), length);
  } catch (const std::exception&) {
    png_error(png, "out of memory");
  }
}
void flush(png_structp) {}
void on_error(png_structp png, png_const_charp message) {
  auto* text = static_cast<std::string*>(png_get_error_ptr(png));
  *text = message;
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

// 16 bit: libpng's stream API. The simplified API would mark 16-bit samples as linear light
// (gAMA 1.0), so that viewers would show them brighter than the same window at 8 bit; this
// writes the samples with no colour-space chunk, as display values like the 8-bit ones.
// Nothing with a destructor is created between setjmp and the calls that may jump back.
std::string encode_grey16(const std::vector<std::uint16_t>& grey, int width, int height,
                          PngCompression compression) {
  std::string png, message;
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[static_cast<std::size_t>(y)] =
        reinterpret_cast<png_bytep>(const_cast<std::uint16_t*>(grey.data())) +
        2 * static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
  png_structp p = png_create_write_struct(PNG_LIBPNG_VER_STRING, &message, on_error, on_warning);
  png_infop info = p ? png_create_info_struct(p) : nullptr;
  if (!info) {
    png_destroy_write_struct(&p, nullptr);
    throw Error("cannot encode the PNG: out of memory");
  }
  if (setjmp(png_jmpbuf(p))) {
    png_destroy_write_struct(&p, &info);
    throw Error("cannot encode the PNG: " + message);
  }
  png_set_write_fn(p, &png, append, flush);
  if (compression == PngCompression::fast) {  // what PNG_IMAGE_FLAG_FAST sets at 8 bit
    png_set_filter(p, PNG_FILTER_TYPE_BASE, PNG_NO_FILTERS);
    png_set_compression_level(p, 3);
  }
  png_set_IHDR(p, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 16,
               PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(p, info);
  if constexpr (std::endian::native == std::endian::little) png_set_swap(p);  // PNG: big-endian
  png_write_image(p, rows.data());
  png_write_end(p, info);
  png_destroy_write_struct(&p, &info);
  return png;
}

}  // namespace

std::string encode_png(const Image& img, std::pair<double, double> window, bool invert,
                       int bit_depth, PngCompression compression) {
  if (bit_depth != 8 && bit_depth != 16)
    throw UsageError("PNG bit depth must be 8 or 16, not " + std::to_string(bit_depth));
  if (img.width <= 0 || img.height <= 0 ||
      img.pixels.size() != static_cast<std::size_t>(img.width) * img.height)
    throw UsageError("cannot encode a PNG of an empty or inconsistent image");
  if (bit_depth == 8)
    return encode_grey8(grey8(img, window, invert), img.width, img.height, compression);
  return encode_grey16(grey16(img, window, invert), img.width, img.height, compression);
}

}  // namespace fvr::io
