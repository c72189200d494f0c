// Projection stacks: images to one W x H x V float volume file and back, through volume_io.
#include "fvr/io/stack.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "fvr/error.h"
#include "fvr/io/image_input.h"
#include "fvr/io/image_output.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "itk_support.h"

namespace fvr::io {

namespace {

constexpr std::initializer_list<const char*> kStackExtensions = {
    ".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz",
    ".mrc",  ".mrcs", ".map", ".rec", ".tif", ".tiff"};

std::string extension_list() {
  std::string list;
  for (const char* e : kStackExtensions) list += std::string(list.empty() ? "" : " ") + e;
  return list;
}

// Spacings read from MRC cell lengths and TIFF resolutions are float-rounded.
bool same_spacing(double a, double b) {
  return std::abs(a - b) <= 1e-6 * std::max(a, b);
}

}  // namespace

bool is_stack_extension(const std::string& path) {
  return has_extension(path, kStackExtensions);
}

void check_stack_output(const std::string& path) {
  check_not_an_input(path);
  if (!is_stack_extension(path))
    throw UsageError("stack '" + path + "': unsupported extension '" + extension_of(path) +
                     "' (use " + extension_list() + ")");
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
  if (access(parent.empty() ? "." : parent.c_str(), W_OK) != 0)
    throw Error("cannot write '" + path + "': folder is not writable");
}

void write_stack(const std::vector<Image>& images, const std::string& path) {
  // Step 1: one size and spacing, finite pixels.
  check_stack_output(path);
  if (images.empty()) throw UsageError("cannot write '" + path + "': a stack needs one image");
  const Image& first = images.front();
  std::int64_t bad = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const Image& img = images[i];
    if (img.width != first.width || img.height != first.height ||
        img.pixel_spacing != first.pixel_spacing ||
        img.pixels.size() != static_cast<std::size_t>(img.width) * img.height || img.width < 1 ||
        img.height < 1)
      throw UsageError("cannot write '" + path + "': image " + std::to_string(i) +
                       " is empty or differs in size or pixel spacing from image 0");
    for (float p : img.pixels) bad += !std::isfinite(p);
  }
  if (bad > 0)
    throw Error("cannot write '" + path + "': the stack has " + std::to_string(bad) +
                " NaN or infinite pixels; nothing was written");
  // Step 2: the images as the slices of one buffer, row 0 first, spacing (ps, ps, 1).
  StackBuffer stack(first.width, first.height, first.pixel_spacing, images.size());
  for (std::size_t i = 0; i < images.size(); ++i) stack.set(i, images[i]);
  stack.write(path);
}

void StackBuffer::Free::operator()(float* p) const {
  std::free(p);
}

StackBuffer::StackBuffer(int width, int height, double pixel_spacing, std::size_t views)
    : width_(width), height_(height), pixel_spacing_(pixel_spacing), views_(views) {
  if (width < 1 || height < 1 || views < 1)
    throw UsageError("a stack needs one image of at least one pixel (" + std::to_string(width) +
                     " x " + std::to_string(height) + ", " + std::to_string(views) + " views)");
  const double bytes = sizeof(float) * static_cast<double>(width) * height * views;
  require_memory(bytes, 0,
                 "a stack of " + std::to_string(views) + " views of " + std::to_string(width) +
                     " x " + std::to_string(height));
  data_.reset(static_cast<float*>(allocate_huge_pages(static_cast<std::size_t>(bytes))));
  set_.assign(views, false);
}

void StackBuffer::set(std::size_t view, const Image& image) {
  if (view >= views_ || image.width != width_ || image.height != height_ ||
      image.pixel_spacing != pixel_spacing_ ||
      image.pixels.size() != static_cast<std::size_t>(width_) * height_)
    throw UsageError("stack image " + std::to_string(view) +
                     " is out of range or differs in size or pixel spacing from the stack's");
  std::int64_t bad = 0;
  for (float p : image.pixels) bad += !std::isfinite(p);
  if (bad > 0)
    throw Error("stack image " + std::to_string(view) + " has " + std::to_string(bad) +
                " NaN or infinite pixels");
  std::copy(image.pixels.begin(), image.pixels.end(), data_.get() + view * image.pixels.size());
  set_[view] = true;
}

void StackBuffer::write(const std::string& path) const {
  check_stack_output(path);
  if (const auto unset = std::count(set_.begin(), set_.end(), false); unset > 0)
    throw UsageError("cannot write '" + path + "': " + std::to_string(unset) + " of " +
                     std::to_string(views_) + " stack images were not set");
  VolumeGeometry g;
  g.size = {width_, height_, static_cast<std::int64_t>(views_)};
  g.spacing = {pixel_spacing_, pixel_spacing_, 1.0};
  write_volume_data(g, data_.get(), path);
}

StackInfo read_stack_info(const std::string& path) {
  const VolumeInfo info = read_volume_info(path);
  const std::string where = "'" + path + "'";
  if (info.dimensions != 2 && info.dimensions != 3)
    throw Error(where + " is a " + std::to_string(info.dimensions) +
                "-D image; a stack is W x H x V");
  if (info.components != 1)
    throw Error(where + " has " + std::to_string(info.components) +
                " components; a stack holds scalar pixels");
  if (!(info.spacing[0] > 0) || !std::isfinite(info.spacing[0]) ||
      !same_spacing(info.spacing[0], info.spacing[1])) {
    std::ostringstream s;
    s << where << " has pixel spacing " << info.spacing[0] << " x " << info.spacing[1]
      << "; a stack has square pixels of positive size";
    throw Error(s.str());
  }
  for (int a = 0; a < 3; ++a)
    if (info.size[a] < 1 || info.size[a] > 1000000)
      throw Error(where + " has an image size or view count out of range");
  StackInfo s;
  s.width = static_cast<int>(info.size[0]);
  s.height = static_cast<int>(info.size[1]);
  s.views = static_cast<int>(info.size[2]);
  s.pixel_spacing = info.spacing[0];
  return s;
}

std::vector<Image> read_stack(const std::string& path, std::size_t max_bytes) {
  // Step 1: the header; refuse early.
  const StackInfo info = read_stack_info(path);
  const double pixels = static_cast<double>(info.width) * info.height * info.views;
  const double bytes = 2.0 * sizeof(float) * pixels;  // the file's volume and the images
  if (bytes > static_cast<double>(max_bytes))
    throw Error("cannot read '" + path + "': needs " + format_bytes(bytes) + " for the stack (" +
                std::to_string(info.width) + " x " + std::to_string(info.height) + " x " +
                std::to_string(info.views) + " float32), only " +
                format_bytes(static_cast<double>(max_bytes)) + " available");
  // Step 2: the pixels, one image per slice (a 2-D file is one view).
  std::vector<Image> images;
  if (info.views == 1 && read_volume_info(path).dimensions == 2) {
    Image one = read_image(path);
    one.pixel_spacing = info.pixel_spacing;
    images.push_back(std::move(one));
  } else {
    const Volume v = read_stack_voxels(path, max_bytes);
    const std::size_t n = static_cast<std::size_t>(info.width) * info.height;
    for (int k = 0; k < info.views; ++k) {
      Image img(info.width, info.height, info.pixel_spacing);
      std::copy(v.data.begin() + static_cast<std::ptrdiff_t>(k * n),
                v.data.begin() + static_cast<std::ptrdiff_t>((k + 1) * n), img.pixels.begin());
      images.push_back(std::move(img));
    }
  }
  // Step 3: finite pixels only.
  std::int64_t bad = 0;
  for (const Image& img : images)
    for (float p : img.pixels) bad += !std::isfinite(p);
  if (bad > 0)
    throw Error("cannot read '" + path + "': the stack has " + std::to_string(bad) +
                " NaN or infinite pixels");
  return images;
}

}  // namespace fvr::io
