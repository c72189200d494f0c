// Reading 2-D images back as float: grey images and the three channels of colour ones.
#include "fvr/io/image_input.h"

#include <algorithm>
#include <string>

#include "fvr/error.h"
#include "itkImage.h"
#include "itkImageFileReader.h"
#include "itkVectorImage.h"
#include "itk_support.h"

namespace fvr::io {

namespace {

// The reader of a 2-D image file (a 3-D file with one slice counts as 2-D), its header read.
itk::ImageIOBase::Pointer open_2d_image(const std::string& path) {
  auto io = create_reader_io(path, ".png .nrrd .nhdr .mha .mhd .nii .nii.gz .tif .tiff");
  io->SetFileName(path);
  io->ReadImageInformation();
  for (unsigned a = 2; a < io->GetNumberOfDimensions(); ++a)
    if (io->GetDimensions(a) != 1) throw Error("cannot read '" + path + "': it is not a 2-D image");
  return io;
}

}  // namespace

std::array<Image, 3> read_colour_image(const std::string& path) {
  ensure_itk_ready();
  check_exists(path);
  CaptureCerr printed;
  try {
    // Step 1: header; a 2-D image (or one slice) of 3 components.
    auto io = open_2d_image(path);
    if (io->GetNumberOfComponents() != 3)
      throw Error("cannot read '" + path + "': it has " +
                  std::to_string(io->GetNumberOfComponents()) + " components, not 3");
    // Step 2: interleaved float components, split into channels.
    using VectorImage2 = itk::VectorImage<float, 2>;
    auto reader = itk::ImageFileReader<VectorImage2>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->Update();
    const VectorImage2* image = reader->GetOutput();
    const auto size = image->GetLargestPossibleRegion().GetSize();
    std::array<Image, 3> out;
    for (auto& channel : out)
      channel = Image(static_cast<int>(size[0]), static_cast<int>(size[1]), image->GetSpacing()[0]);
    const float* buffer = image->GetBufferPointer();
    for (std::size_t i = 0; i < out[0].pixels.size(); ++i)
      for (std::size_t c = 0; c < 3; ++c) out[c].pixels[i] = buffer[3 * i + c];
    return out;
  } catch (const itk::ExceptionObject& e) {
    throw Error("cannot read '" + path + "': " + short_description(e, printed.text()));
  }
}

Image read_image(const std::string& path) {
  ensure_itk_ready();
  check_exists(path);
  CaptureCerr printed;
  try {
    // Step 1: header; a 3-D file with one slice counts as 2-D.
    auto io = open_2d_image(path);
    // Step 2: pixels as float (colour converted to grey by ITK).
    using FloatImage2 = itk::Image<float, 2>;
    auto reader = itk::ImageFileReader<FloatImage2>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->Update();
    const FloatImage2* image = reader->GetOutput();
    const auto size = image->GetLargestPossibleRegion().GetSize();
    Image out(static_cast<int>(size[0]), static_cast<int>(size[1]), image->GetSpacing()[0]);
    const float* buffer = image->GetBufferPointer();
    std::copy(buffer, buffer + out.pixels.size(), out.pixels.begin());
    return out;
  } catch (const itk::ExceptionObject& e) {
    throw Error("cannot read '" + path + "': " + short_description(e, printed.text()));
  }
}

}  // namespace fvr::io
