// Writing volumes: ITK's writers over the caller's voxels, the formats' limits checked first,
// through a temporary file renamed into place (file_safety.cpp).
#include "fvr/io/volume_io.h"

#include <filesystem>
#include <string>
#include <system_error>

#include "fvr/error.h"
#include "itkImage.h"
#include "itkImageFileWriter.h"
#include "itk_support.h"

namespace fvr::io {

namespace fs = std::filesystem;

namespace {

using FloatImage3 = itk::Image<float, 3>;

}  // namespace

namespace {

bool is_identity(const Mat3& m) {
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c)
      if (m.m[a][c] != (a == c ? 1.0 : 0.0)) return false;
  return true;
}

constexpr std::initializer_list<const char*> kWritableVolumeExtensions = {
    ".nrrd", ".nhdr", ".mha", ".mhd",  ".nii", ".nii.gz", ".vtk",
    ".mrc",  ".map",  ".rec", ".mrcs", ".tif", ".tiff"};

// MRC holds spacing and origin but no orientation; TIFF only the x and y spacing. What a format
// cannot hold is refused rather than lost.
void check_format_holds(const VolumeGeometry& v, const std::string& path) {
  const bool mrc = has_extension(path, kMrcExtensions);
  const bool tiff = has_extension(path, {".tif", ".tiff"});
  if (!mrc && !tiff) return;
  const std::string format = mrc ? "MRC" : "TIFF";
  const std::string instead = "; write .nrrd, .mha or .nii to keep it";
  if (!is_identity(v.direction))
    throw UsageError("cannot write '" + path + "': " + format +
                     " files hold no orientation, and the volume's direction is not the "
                     "identity" +
                     instead);
  if (tiff && (v.origin.x != 0 || v.origin.y != 0 || v.origin.z != 0))
    throw UsageError("cannot write '" + path +
                     "': TIFF files hold no origin, and the volume's "
                     "is not 0" +
                     instead);
  if (tiff && v.spacing.z != 1)
    throw UsageError("cannot write '" + path +
                     "': TIFF files hold no slice spacing, and the "
                     "volume's z spacing is not 1" +
                     instead + " (or .mrc)");
}

}  // namespace

void check_volume_output(const VolumeGeometry& geometry, const std::string& path) {
  check_not_an_input(path);
  check_writable_extension(path, kWritableVolumeExtensions);
  check_format_holds(geometry, path);
  const fs::path dir = fs::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !fs::is_directory(dir, ec))
    throw Error("cannot write '" + path + "': folder '" + dir.string() + "' does not exist");
}

void write_volume(const Volume& v, const std::string& path) {
  validate(v);
  write_volume_data(v.geometry(), v.data.data(), path);
}

void write_volume_data(const VolumeGeometry& geometry, const float* data, const std::string& path) {
  ensure_itk_ready();
  validate_geometry(geometry);
  check_writable_extension(path, kWritableVolumeExtensions);
  check_format_holds(geometry, path);
  // Step 1: an ITK image with the volume's geometry over the caller's voxels (not copied; the
  // writers only read them).
  auto image = FloatImage3::New();
  FloatImage3::SizeType size;
  FloatImage3::SpacingType spacing;
  FloatImage3::PointType origin;
  FloatImage3::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    size[a] = static_cast<itk::SizeValueType>(geometry.size[a]);
    spacing[a] = geometry.spacing[a];
    origin[a] = geometry.origin[a];
    for (unsigned c = 0; c < 3; ++c) direction(a, c) = geometry.direction.m[a][c];
  }
  image->SetRegions(FloatImage3::RegionType(size));
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  image->GetPixelContainer()->SetImportPointer(
      const_cast<float*>(data), static_cast<itk::SizeValueType>(geometry.voxel_count()), false);
  // Step 2: write through a temporary folder.
  write_atomically(path, [&](const std::string& tmp) {
    CaptureCerr printed;
    try {
      auto writer = itk::ImageFileWriter<FloatImage3>::New();
      writer->SetFileName(tmp);
      if (auto io = explicit_io(path)) writer->SetImageIO(io);
      writer->SetInput(image);
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw Error("cannot write '" + path + "': " + short_description(e, printed.text()));
    }
  });
}

}  // namespace fvr::io
