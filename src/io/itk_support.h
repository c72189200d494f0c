// Private helpers shared by the ITK-based IO translation units (not part of the library API).
#pragma once

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>

#include "fvr/error.h"
#include "itkGDCMImageIOFactory.h"
#include "itkImageIOBase.h"
#include "itkImageIOFactory.h"
#include "itkMRCImageIO.h"
#include "itkMRCImageIOFactory.h"
#include "itkMetaImageIOFactory.h"
#include "itkNiftiImageIOFactory.h"
#include "itkNrrdImageIOFactory.h"
#include "itkObjectFactoryBase.h"
#include "itkPNGImageIOFactory.h"
#include "itkTIFFImageIOFactory.h"
#include "itkVTKImageIOFactory.h"

namespace fvr::io {

inline constexpr const char* kVolumeExtensions =
    ".nrrd .nhdr .mha .mhd .nii .nii.gz .vtk .mrc .map .rec .mrcs .tif .tiff, or a DICOM folder";

// MRC/CCP4 files by extension; ITK's MRCImageIO claims only .mrc and .rec (and files with the
// "MAP " stamp), so fvr names it explicitly for the others.
inline constexpr std::initializer_list<const char*> kMrcExtensions = {".mrc", ".map", ".rec",
                                                                      ".mrcs"};

// Registers a factory unless it is already there (ITK_USE_FILE builds register at start-up).
template <typename Factory>
void register_factory_once() {
  const std::string name = Factory::New()->GetNameOfClass();
  for (auto* f : itk::ObjectFactoryBase::GetRegisteredFactories())
    if (name == f->GetNameOfClass()) return;
  Factory::RegisterOneFactory();
}

// Silences ITK's warnings on stderr and makes sure every format fvr uses is available.
inline void ensure_itk_ready() {
  static std::once_flag once;
  std::call_once(once, [] {
    itk::Object::GlobalWarningDisplayOff();
    register_factory_once<itk::NrrdImageIOFactory>();
    register_factory_once<itk::NiftiImageIOFactory>();
    register_factory_once<itk::MetaImageIOFactory>();
    register_factory_once<itk::VTKImageIOFactory>();
    register_factory_once<itk::GDCMImageIOFactory>();
    register_factory_once<itk::PNGImageIOFactory>();
    register_factory_once<itk::TIFFImageIOFactory>();
    register_factory_once<itk::MRCImageIOFactory>();
  });
}

// Lower-case extension, with ".nii.gz" kept whole.
inline std::string extension_of(const std::string& path) {
  std::string name = std::filesystem::path(path).filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (name.size() > 7 && name.ends_with(".nii.gz")) return ".nii.gz";
  return std::filesystem::path(name).extension().string();
}

inline bool has_extension(const std::string& path, std::initializer_list<const char*> exts) {
  const std::string ext = extension_of(path);
  return std::any_of(exts.begin(), exts.end(), [&](const char* e) { return ext == e; });
}

inline void check_writable_extension(const std::string& path,
                                     std::initializer_list<const char*> exts) {
  if (has_extension(path, exts)) return;
  std::string list;
  for (const char* e : exts) list += std::string(list.empty() ? "" : " ") + e;
  throw UsageError("cannot write '" + path + "': unsupported file extension '" +
                   extension_of(path) + "'; supported: " + list);
}

inline void check_exists(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error("cannot read '" + path + "': no such file or directory");
}

inline std::string one_line(std::string text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    if (!(c == ' ' && (out.empty() || out.back() == ' '))) out += c;
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out.size() > 300 ? out.substr(0, 297) + "..." : out;
}

// The useful part of an ITK exception: no "itk::ERROR: Class(0x...):" decoration, only the
// innermost message of a teem (NRRD) error chain; what MetaIO or GDCM printed is appended.
inline std::string short_description(const itk::ExceptionObject& e,
                                     const std::string& printed = "") {
  std::string d = e.GetDescription();
  for (const char* tag : {"itk::ERROR: ", "ITK ERROR: "})
    if (d.starts_with(tag)) d.erase(0, std::string(tag).size());
  const auto paren = d.find("): ");
  if (paren != std::string::npos && d.find('(') < paren && d.find(' ') > d.find('('))
    d.erase(0, paren + 3);
  if (const auto nrrd = d.rfind("[nrrd] "); nrrd != std::string::npos) {
    // Innermost non-empty teem line, without its function name.
    std::string last;
    for (auto at = d.find("[nrrd] "); at != std::string::npos; at = d.find("[nrrd] ", at + 1)) {
      std::string line = d.substr(at + 7, d.find('\n', at) - at - 7);
      if (const auto colon = line.find(": "); colon != std::string::npos)
        line.erase(0, colon + 2);
      else if (!line.empty() && line.back() == ':')
        line.clear();
      if (!one_line(line).empty()) last = line;
    }
    d = "NRRD: " + last;
  } else {
    d = d.substr(0, d.find('\n'));  // later lines are stale errno text
  }
  d = one_line(d);
  if (!one_line(printed).empty())
    d += (d.empty() ? "" : " (") + one_line(printed) + (d.empty() ? "" : ")");
  return d.empty() ? "unreadable file" : d;
}

// Collects what ITK's bundled readers (MetaIO, GDCM) print on std::cerr, for error messages.
// Nests; IO calls holding one are serialised.
class CaptureCerr {
 public:
  CaptureCerr() : lock_(mutex()), old_(std::cerr.rdbuf(buffer_.rdbuf())) {}
  ~CaptureCerr() { std::cerr.rdbuf(old_); }
  CaptureCerr(const CaptureCerr&) = delete;
  CaptureCerr& operator=(const CaptureCerr&) = delete;
  std::string text() const { return buffer_.str(); }

 private:
  static std::recursive_mutex& mutex() {
    static std::recursive_mutex m;
    return m;
  }
  std::lock_guard<std::recursive_mutex> lock_;
  std::ostringstream buffer_;
  std::streambuf* old_;
};

// The ImageIO of a file fvr names by extension (MRC/CCP4), else none: ITK's factories decide.
inline itk::ImageIOBase::Pointer explicit_io(const std::string& path) {
  if (has_extension(path, kMrcExtensions)) return itk::MRCImageIO::New().GetPointer();
  return nullptr;
}

inline itk::ImageIOBase::Pointer create_reader_io(const std::string& path,
                                                  const char* supported = kVolumeExtensions) {
  if (auto io = explicit_io(path)) return io;
  auto io = itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::IOFileModeEnum::ReadMode);
  if (!io) {
    throw Error(
        "cannot read '" + path +
        "': the file format is not recognised (or the file is corrupt); supported: " + supported);
  }
  return io;
}

inline std::string format_name(const itk::ImageIOBase& io) {
  const std::string cls = io.GetNameOfClass();
  if (cls == "NrrdImageIO") return "NRRD";
  if (cls == "NiftiImageIO") return "NIfTI";
  if (cls == "MetaImageIO") return "MetaImage";
  if (cls == "VTKImageIO") return "VTK";
  if (cls == "GDCMImageIO") return "DICOM";
  if (cls == "PNGImageIO") return "PNG";
  if (cls == "TIFFImageIO") return "TIFF";
  if (cls == "MRCImageIO") return "MRC";
  return cls.ends_with("ImageIO") ? cls.substr(0, cls.size() - 7) : cls;
}

// "uint16", "float32", ... from ITK's component type and size.
inline std::string component_type_name(const itk::ImageIOBase& io) {
  using C = itk::IOComponentEnum;
  const auto t = io.GetComponentType();
  const std::string bits = std::to_string(8 * io.GetComponentSize());
  switch (t) {
    case C::UCHAR:
    case C::USHORT:
    case C::UINT:
    case C::ULONG:
    case C::ULONGLONG:
      return "uint" + bits;
    case C::CHAR:
    case C::SHORT:
    case C::INT:
    case C::LONG:
    case C::LONGLONG:
      return "int" + bits;
    case C::FLOAT:
    case C::DOUBLE:
    case C::LDOUBLE:
      return "float" + bits;
    default:
      return "unknown";
  }
}

}  // namespace fvr::io
