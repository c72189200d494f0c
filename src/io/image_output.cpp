#include "fvr/io/image_output.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/percentile.h"
#include "itkImage.h"
#include "itkImageFileWriter.h"
#include "itkRGBPixel.h"
#include "itkVector.h"
#include "itk_support.h"

namespace fvr::io {

namespace {

constexpr std::initializer_list<const char*> kImageExtensions = {
    ".png", ".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz", ".tif", ".tiff"};

// An ITK 2-D image of the fvr image's size, row 0 first, with the given geometry.
template <typename Pixel>
typename itk::Image<Pixel, 2>::Pointer make_itk_image(const Image& img, double spacing,
                                                      double origin_x, double origin_y) {
  using ItkImage = itk::Image<Pixel, 2>;
  auto image = ItkImage::New();
  typename ItkImage::SizeType size;
  size[0] = static_cast<itk::SizeValueType>(img.width);
  size[1] = static_cast<itk::SizeValueType>(img.height);
  image->SetRegions(typename ItkImage::RegionType(size));
  typename ItkImage::SpacingType s;
  s.Fill(spacing);
  image->SetSpacing(s);
  typename ItkImage::PointType o;
  o[0] = origin_x;
  o[1] = origin_y;
  image->SetOrigin(o);
  image->Allocate();
  return image;
}

template <typename ItkImagePointer>
void write_itk(const ItkImagePointer& image, const std::string& path) {
  write_atomically(path, [&](const std::string& tmp) {
    CaptureCerr printed;
    try {
      using ItkImage = typename ItkImagePointer::ObjectType;
      auto writer = itk::ImageFileWriter<ItkImage>::New();
      writer->SetFileName(tmp);
      writer->SetInput(image);
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw Error("cannot write '" + path + "': " + short_description(e, printed.text()));
    }
  });
}

void check_window(double lo, double hi) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    std::ostringstream s;
    s << "window [" << lo << ", " << hi << "] is empty; the high end must exceed the low end";
    throw UsageError(s.str());
  }
}

// Windowed grey level: v' = clamp((value - lo) / (hi - lo), 0, 1) (NaN: 0), dense = dark
// unless invert, rounded to the nearest level (v' * max + 1/2 truncated: v' >= 0). Written
// without branches or library calls, so that the loops over an image vectorise (a library
// rounding call per pixel keeps them scalar).
template <typename Pixel>
inline Pixel grey_level(float value, double lo, double hi, bool invert) {
  constexpr double kMax = std::numeric_limits<Pixel>::max();
  double v = (value - lo) / (hi - lo);
  v = v > 0 ? (v < 1 ? v : 1.0) : 0.0;  // (NaN compares false: 0)
  v = invert ? v : 1.0 - v;
  return static_cast<Pixel>(v * kMax + 0.5);
}

template <typename Pixel>
std::vector<Pixel> grey_levels(const Image& img, std::pair<double, double> window, bool invert) {
  check_window(window.first, window.second);
  std::vector<Pixel> out(img.pixels.size());
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    out[i] = grey_level<Pixel>(img.pixels[i], window.first, window.second, invert);
  return out;
}

// Encoded in memory (encode_png), then written.
void write_png(const Image& img, const std::string& path, const OutputOptions& opt) {
  const std::string png = encode_png(img, opt.window ? *opt.window : auto_window(img), opt.invert,
                                     opt.bit_depth, opt.png_compression);
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(png.data(), static_cast<std::streamsize>(png.size()));
    out.close();
    if (!out) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  });
}

// The three channels windowed alike into one RGB PNG.
template <typename Component>
void write_colour_png(const std::array<Image, 3>& rgb, const std::string& path,
                      const OutputOptions& opt) {
  const auto [lo, hi] = opt.window ? *opt.window : auto_window(rgb);
  check_window(lo, hi);
  auto image = make_itk_image<itk::RGBPixel<Component>>(rgb[0], 1.0, 0.0, 0.0);
  auto* out = image->GetBufferPointer();
  for (std::size_t i = 0; i < rgb[0].pixels.size(); ++i)
    for (unsigned c = 0; c < 3; ++c)
      out[i][c] = grey_level<Component>(rgb[c].pixels[i], lo, hi, opt.invert);
  write_itk(image, path);
}

bool consistent(const Image& img) {
  return img.width > 0 && img.height > 0 &&
         img.pixels.size() == static_cast<std::size_t>(img.width) * img.height;
}

}  // namespace

bool is_supported_image_extension(const std::string& path) {
  return has_extension(path, kImageExtensions);
}

std::pair<double, double> auto_window(const Image& img) {
  return percentile_range(img.pixels, 0.005, 0.995);
}

std::vector<std::uint8_t> grey8(const Image& img, std::pair<double, double> window, bool invert) {
  return grey_levels<std::uint8_t>(img, window, invert);
}

std::vector<std::uint16_t> grey16(const Image& img, std::pair<double, double> window, bool invert) {
  return grey_levels<std::uint16_t>(img, window, invert);
}

void write_image(const Image& img, const std::string& path, const OutputOptions& opt) {
  ensure_itk_ready();
  check_writable_extension(path, kImageExtensions);
  if (img.width <= 0 || img.height <= 0 ||
      img.pixels.size() != static_cast<std::size_t>(img.width) * img.height)
    throw UsageError("cannot write '" + path + "': the image is empty or inconsistent");
  if (extension_of(path) == ".png") return write_png(img, path, opt);
  // Float formats: line integrals as they are, image centre at plane coordinate (0, 0).
  const double ps = img.pixel_spacing;
  auto image =
      make_itk_image<float>(img, ps, -(img.width - 1) / 2.0 * ps, -(img.height - 1) / 2.0 * ps);
  std::copy(img.pixels.begin(), img.pixels.end(), image->GetBufferPointer());
  write_itk(image, path);
}

std::pair<double, double> auto_window(const std::array<Image, 3>& rgb) {
  // The three channels side by side, as one image.
  Image all(rgb[0].width * 3, rgb[0].height, rgb[0].pixel_spacing);
  all.pixels.clear();
  for (const Image& channel : rgb)
    all.pixels.insert(all.pixels.end(), channel.pixels.begin(), channel.pixels.end());
  return auto_window(all);
}

void write_colour_image(const std::array<Image, 3>& rgb, const std::string& path,
                        const OutputOptions& opt) {
  ensure_itk_ready();
  check_writable_extension(path, kImageExtensions);
  for (const Image& channel : rgb) {
    if (!consistent(channel) || channel.width != rgb[0].width || channel.height != rgb[0].height)
      throw UsageError("cannot write '" + path +
                       "': the colour channels are empty, inconsistent or of different sizes");
  }
  if (extension_of(path) == ".png") {
    if (opt.bit_depth == 8) return write_colour_png<std::uint8_t>(rgb, path, opt);
    if (opt.bit_depth == 16) return write_colour_png<std::uint16_t>(rgb, path, opt);
    throw UsageError("PNG bit depth must be 8 or 16, not " + std::to_string(opt.bit_depth));
  }
  // Float formats: 3-component pixels (r, g, b line integrals), geometry as write_image's.
  const Image& first = rgb[0];
  const double ps = first.pixel_spacing;
  auto image = make_itk_image<itk::Vector<float, 3>>(first, ps, -(first.width - 1) / 2.0 * ps,
                                                     -(first.height - 1) / 2.0 * ps);
  auto* out = image->GetBufferPointer();
  for (std::size_t i = 0; i < first.pixels.size(); ++i)
    for (unsigned c = 0; c < 3; ++c) out[i][c] = rgb[c].pixels[i];
  write_itk(image, path);
}

}  // namespace fvr::io
