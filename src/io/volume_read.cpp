// Reading volumes: ITK's readers, DICOM series, MRC geometry, the checks that refuse what
// cannot be rendered before a voxel is read, truncated files, and raw NRRD planes read in place.
#include "fvr/io/volume_io.h"

#include <stdlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <optional>
#include <sstream>
#include <system_error>
#include <vector>

#include <zlib.h>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "itkGDCMImageIO.h"
#include "itkGDCMSeriesFileNames.h"
#include "itkImage.h"
#include "itkImageFileReader.h"
#include "itkImageIOFactory.h"
#include "itkImageRegionConstIterator.h"
#include "itkImageSeriesReader.h"
#include "itkMRCHeaderObject.h"
#include "itkMRCImageIO.h"
#include "itkMetaDataObject.h"
#include "itkMetaImageIO.h"
#include "itkNiftiImageIO.h"
#include "itkNrrdImageIO.h"
#include "itkVTKImageIO.h"
#include "itkVectorImage.h"
#include "itk_support.h"

namespace fvr::io {

namespace fs = std::filesystem;

namespace {

using FloatImage3 = itk::Image<float, 3>;
using VectorImage3 = itk::VectorImage<float, 3>;

// The folder's DICOM series with the most files, sorted by slice position.
std::vector<std::string> dicom_series_files(const std::string& dir) {
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(true);
  names->SetDirectory(dir);
  std::vector<std::string> best;
  for (const auto& uid : names->GetSeriesUIDs()) {
    auto files = names->GetFileNames(uid);
    if (files.size() > best.size()) best = files;
  }
  if (best.empty()) throw Error("cannot read '" + dir + "': the folder holds no DICOM series");
  return best;
}

using SeriesReader = itk::ImageSeriesReader<FloatImage3>;

SeriesReader::Pointer make_series_reader(const std::vector<std::string>& files) {
  auto reader = SeriesReader::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileNames(files);
  reader->MetaDataDictionaryArrayUpdateOff();
  return reader;
}

// Copies the geometry of an ITK image (or image IO) into the VolumeInfo fields.
void copy_geometry(const itk::ImageBase<3>* image, VolumeInfo& info) {
  const auto region = image->GetLargestPossibleRegion().GetSize();
  for (unsigned a = 0; a < 3; ++a) {
    info.size[a] = static_cast<std::int64_t>(region[a]);
    info.spacing[a] = image->GetSpacing()[a];
    info.origin[a] = image->GetOrigin()[a];
    for (unsigned c = 0; c < 3; ++c) info.direction.m[a][c] = image->GetDirection()(a, c);
  }
}

void copy_geometry(itk::ImageIOBase& io, VolumeInfo& info) {
  info.dimensions = static_cast<int>(io.GetNumberOfDimensions());
  info.components = static_cast<int>(io.GetNumberOfComponents());
  info.component_type = component_type_name(io);
  const unsigned n = std::min(3u, io.GetNumberOfDimensions());
  for (unsigned a = 0; a < 3; ++a) {
    info.size[a] = a < n ? static_cast<std::int64_t>(io.GetDimensions(a)) : 1;
    info.spacing[a] = a < n ? io.GetSpacing(a) : 1.0;
    info.origin[a] = a < n ? io.GetOrigin(a) : 0.0;
    for (unsigned c = 0; c < 3; ++c) {
      const bool stored = a < n && c < n;
      info.direction.m[a][c] = stored ? io.GetDirection(c)[a] : (a == c ? 1.0 : 0.0);
    }
  }
}

VolumeInfo read_dicom_info(const std::string& dir, SeriesReader::Pointer* keep = nullptr) {
  const auto files = dicom_series_files(dir);
  auto reader = make_series_reader(files);
  reader->UpdateOutputInformation();
  VolumeInfo info;
  info.path = dir;
  info.format = "DICOM series";
  auto& io = *reader->GetImageIO();
  info.dimensions = 3;
  info.components = static_cast<int>(io.GetNumberOfComponents());
  info.component_type = component_type_name(io);
  copy_geometry(reader->GetOutput(), info);
  info.slice_count = static_cast<int>(files.size());
  if (keep) *keep = reader;
  return info;
}

// The MRC header ITK read (its metadata), or null.
const itk::MRCHeaderObject* mrc_header(itk::ImageIOBase& io) {
  itk::MRCHeaderObject::ConstPointer header;
  if (!dynamic_cast<itk::MRCImageIO*>(&io) ||
      !itk::ExposeMetaData(io.GetMetaDataDictionary(), itk::MRCImageIO::m_MetaDataHeaderName,
                           header))
    return nullptr;
  return header.GetPointer();  // held by the dictionary as long as the IO lives
}

// MRC/CCP4: voxel size in angstroms = cell length / samples along the axis, computed in double
// (ITK divides in float); axes stored in the order x, y, z only.
void mrc_geometry(itk::ImageIOBase& io, const std::string& path, VolumeInfo& info) {
  const itk::MRCHeaderObject* object = mrc_header(io);
  if (!object) return;
  const auto& h = object->GetHeader();
  if (h.mapc != 1 || h.mapr != 2 || h.maps != 3) {
    std::ostringstream s;
    s << "cannot read '" << path << "': its axis order (MAPC, MAPR, MAPS) is (" << h.mapc << ", "
      << h.mapr << ", " << h.maps << "); fvr reads MRC files stored in the order (1, 2, 3)";
    throw Error(s.str());
  }
  const double cell[3] = {h.xlen, h.ylen, h.zlen};
  const double samples[3] = {static_cast<double>(h.mx), static_cast<double>(h.my),
                             static_cast<double>(h.mz)};
  for (int a = 0; a < 3; ++a)
    if (cell[a] != 0 && samples[a] > 0) info.spacing[a] = cell[a] / samples[a];
}

VolumeInfo read_file_info(const std::string& path, itk::ImageIOBase::Pointer* keep = nullptr) {
  auto io = create_reader_io(path);
  io->SetFileName(path);
  io->ReadImageInformation();
  VolumeInfo info;
  info.path = path;
  info.format = format_name(*io);
  copy_geometry(*io, info);
  mrc_geometry(*io, path, info);
  if (keep) *keep = io;
  return info;
}

std::string gib(double bytes) {
  char buf[32];
  const double g = bytes / (1024.0 * 1024.0 * 1024.0);
  if (g > 0 && g < 0.001) return "< 0.001";
  std::snprintf(buf, sizeof buf, g >= 0.1 || g == 0 ? "%.1f" : "%.3f", g);
  return buf;
}

// Refuses what fvr cannot render, before any voxel is read: `components` is 1 for scalar
// volumes, 3 for colour (RGB or 3-vector) volumes read as three channels.
// A stack's third axis counts its images: its spacing is not checked (RELION writes 0).
void check_readable(const VolumeInfo& info, std::size_t max_bytes, int components = 1,
                    bool stack = false) {
  const std::string where = "'" + info.path + "'";
  if (info.dimensions == 2) throw Error(where + " is a 2-D image; fvr needs a 3-D volume");
  if (info.dimensions != 3) {
    throw Error(where + " is a " + std::to_string(info.dimensions) +
                "-D image; fvr needs a 3-D volume");
  }
  if (info.components != components) {
    throw Error(where + " has " + std::to_string(info.components) +
                (components == 1 ? " components (RGB/vector); fvr needs a scalar volume"
                                 : " components; fvr needs a scalar volume or 3 components "
                                   "(RGB colour or 3-vector)"));
  }
  for (int a = 0; a < (stack ? 2 : 3); ++a) {
    if (!(info.spacing[a] > 0) || !std::isfinite(info.spacing[a])) {
      std::ostringstream s;
      s << where << " has voxel spacing " << info.spacing[a] << " on axis " << a
        << "; spacing must be positive and finite";
      throw Error(s.str());
    }
  }
  const double voxels = static_cast<double>(info.size[0]) * static_cast<double>(info.size[1]) *
                        static_cast<double>(info.size[2]);
  const double bytes = voxels * sizeof(float) * components;
  if (bytes > static_cast<double>(max_bytes)) {
    std::ostringstream s;
    s << "cannot read " << where << ": needs " << gib(bytes) << " GiB for the volume ("
      << (components == 1 ? "" : "3 x ") << info.size[0] << " x " << info.size[1] << " x "
      << info.size[2] << " float32), only " << gib(static_cast<double>(max_bytes))
      << " GiB available";
    throw Error(s.str());
  }
}

// ---- Truncated files. ITK's MetaImage, NIfTI and VTK readers leave the voxels a short file
// lacks unset without an exception (MetaIO only prints), so sizes are checked before reading.

void require_bytes(const std::string& path, const fs::path& file, std::uintmax_t needed) {
  std::error_code ec;
  const auto have = fs::file_size(file, ec);
  if (ec || have < needed) {
    std::ostringstream s;
    s << "cannot read '" << path << "': the file is truncated ('" << file.string() << "' has "
      << (ec ? 0 : have) << " bytes, the header needs " << needed << ")";
    throw Error(s.str());
  }
}

std::string read_head(const fs::path& file, std::size_t n) {
  std::ifstream in(file, std::ios::binary);
  std::string head(n, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

template <typename T>
T load(const std::string& bytes, std::size_t at, bool swap) {
  T value{};
  if (at + sizeof(T) > bytes.size()) return value;
  std::string b = bytes.substr(at, sizeof(T));
  if (swap) std::reverse(b.begin(), b.end());
  std::memcpy(&value, b.data(), sizeof(T));
  return value;
}

// Bytes a NIfTI-1 or NIfTI-2 file needs: voxel offset plus voxels times bitpix / 8. (ITK
// reports float for scaled files, so the stored type comes from the header itself.)
std::uintmax_t nifti_bytes(const std::string& h, std::uintmax_t pixels) {
  for (bool swap : {false, true}) {
    const auto sizeof_hdr = load<std::int32_t>(h, 0, swap);
    if (sizeof_hdr == 348) {
      const auto offset = static_cast<std::uintmax_t>(std::max(load<float>(h, 108, swap), 348.f));
      return offset + pixels * static_cast<std::uintmax_t>(load<std::int16_t>(h, 72, swap)) / 8;
    }
    if (sizeof_hdr == 540) {
      const auto offset = std::max<std::int64_t>(load<std::int64_t>(h, 168, swap), 540);
      return static_cast<std::uintmax_t>(offset) +
             pixels * static_cast<std::uintmax_t>(load<std::int16_t>(h, 14, swap)) / 8;
    }
  }
  return 0;
}

// Uncompressed length of a gzip file: the trailer's ISIZE when it matches, else counted.
std::uintmax_t gzip_length(const std::string& path, std::uintmax_t expected) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const auto size = static_cast<std::uintmax_t>(in.tellg());
  if (size >= 4) {
    unsigned char t[4] = {};
    in.seekg(static_cast<std::streamoff>(size - 4));
    in.read(reinterpret_cast<char*>(t), 4);
    const std::uint32_t isize = t[0] | t[1] << 8 | t[2] << 16 | std::uint32_t{t[3]} << 24;
    if (isize == static_cast<std::uint32_t>(expected)) return expected;
  }
  gzFile gz = gzopen(path.c_str(), "rb");
  if (!gz) return 0;
  std::vector<char> buf(1 << 20);
  std::uintmax_t total = 0;
  for (int got; (got = gzread(gz, buf.data(), static_cast<unsigned>(buf.size()))) > 0;)
    total += static_cast<std::uintmax_t>(got);
  gzclose(gz);
  return total;
}

void check_complete(itk::ImageIOBase& io, const std::string& path) {
  const auto needed = static_cast<std::uintmax_t>(io.GetImageSizeInBytes());
  const std::string ext = extension_of(path);
  if (const itk::MRCHeaderObject* mrc = mrc_header(io)) {
    require_bytes(path, path, mrc->GetHeaderSize() + mrc->GetExtendedHeaderSize() + needed);
  } else if (auto* vtk = dynamic_cast<itk::VTKImageIO*>(&io)) {
    if (io.GetFileType() != itk::IOFileEnum::ASCII)
      require_bytes(path, path, vtk->GetHeaderSize() + needed);
  } else if (auto* meta = dynamic_cast<itk::MetaImageIO*>(&io)) {
    const MetaImage* m = meta->GetMetaImagePointer();
    const std::string data = m->ElementDataFileName();
    if (m->CompressedData() || data == "LIST" || data.find_first_of("% ") != std::string::npos)
      return;
    if (data == "LOCAL") {
      // The voxels follow the line "ElementDataFile = LOCAL".
      const std::string head = read_head(path, 1 << 20);
      const auto line = head.find("ElementDataFile");
      const auto end = line == std::string::npos ? line : head.find('\n', line);
      if (end != std::string::npos) require_bytes(path, path, end + 1 + needed);
    } else {
      const fs::path file = fs::path(path).parent_path() / data;
      require_bytes(path, fs::path(data).is_absolute() ? fs::path(data) : file,
                    needed + static_cast<std::uintmax_t>(std::max(0, m->HeaderSize())));
    }
  } else if (dynamic_cast<itk::NiftiImageIO*>(&io) && (ext == ".nii" || ext == ".nii.gz")) {
    const auto pixels = static_cast<std::uintmax_t>(io.GetImageSizeInPixels());
    if (ext == ".nii") return require_bytes(path, path, nifti_bytes(read_head(path, 544), pixels));
    gzFile gz = gzopen(path.c_str(), "rb");
    std::string head(544, '\0');
    const int got = gz ? gzread(gz, head.data(), static_cast<unsigned>(head.size())) : 0;
    if (gz) gzclose(gz);
    head.resize(static_cast<std::size_t>(std::max(got, 0)));
    const auto expected = nifti_bytes(head, pixels);
    const auto length = gzip_length(path, expected);
    if (length < expected) {
      std::ostringstream s;
      s << "cannot read '" << path << "': the file is truncated (" << length
        << " bytes uncompressed, the header needs " << expected << ")";
      throw Error(s.str());
    }
  }
}

// Moves an ITK float image into an fvr::Volume (geometry and voxels, i fastest).
Volume to_volume(const FloatImage3* image) {
  VolumeInfo geo;
  copy_geometry(image, geo);
  Volume v;
  v.size = geo.size;
  v.spacing = geo.spacing;
  v.origin = geo.origin;
  v.direction = geo.direction;
  const float* buffer = image->GetBufferPointer();
  v.data.assign(buffer, buffer + v.voxel_count());
  return v;
}

// Splits an ITK vector image (components interleaved) into one fvr::Volume per component.
std::vector<Volume> to_volumes(const VectorImage3* image) {
  VolumeInfo geo;
  copy_geometry(image, geo);
  const auto n = static_cast<std::size_t>(image->GetNumberOfComponentsPerPixel());
  std::vector<Volume> out(n);
  for (auto& v : out) {
    v.size = geo.size;
    v.spacing = geo.spacing;
    v.origin = geo.origin;
    v.direction = geo.direction;
    v.data.resize(static_cast<std::size_t>(v.voxel_count()));
  }
  const float* buffer = image->GetBufferPointer();
  for (std::size_t i = 0; i < out[0].data.size(); ++i)
    for (std::size_t c = 0; c < n; ++c) out[c].data[i] = buffer[i * n + c];
  return out;
}

// ---- Raw NRRD planes. ITK's NRRD reader reads the whole file; a raw encoding with one data
// file (attached, or detached by "data file:") holds plane z at a fixed byte offset, so a slab
// is read as its bytes alone and converted as ITK converts (static_cast to float).

struct RawNrrd {
  fs::path data;              // the file holding the voxels
  std::uintmax_t offset = 0;  // of voxel 0 in it
};

// The voxels' file and offset of a raw NRRD with one data file, or nothing (another encoding, a
// list of data files, line skips, a header this does not understand).
std::optional<RawNrrd> raw_nrrd(const std::string& path, const itk::ImageIOBase& io) {
  if (!dynamic_cast<const itk::NrrdImageIO*>(&io)) return std::nullopt;
  const std::string head = read_head(path, 1 << 20);
  if (head.rfind("NRRD", 0) != 0) return std::nullopt;
  std::string encoding, data_file;
  long long byte_skip = 0, line_skip = 0;
  std::size_t at = head.find('\n'), end_of_header = std::string::npos;
  while (at != std::string::npos) {
    const std::size_t next = head.find('\n', at + 1);
    if (next == std::string::npos) break;  // no blank line within the head read
    std::string line = head.substr(at + 1, next - at - 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      end_of_header = next + 1;
      break;
    }
    at = next;
    if (line[0] == '#' || line.find(":=") != std::string::npos) continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string key = line.substr(0, colon), value = line.substr(colon + 1);
    key.erase(std::remove(key.begin(), key.end(), ' '), key.end());
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t") + 1);
    try {
      if (key == "encoding") encoding = value;
      if (key == "datafile") data_file = value;
      if (key == "byteskip") byte_skip = std::stoll(value);
      if (key == "lineskip") line_skip = std::stoll(value);
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }
  if (encoding != "raw" || line_skip != 0 || byte_skip < -1) return std::nullopt;
  RawNrrd raw;
  if (data_file.empty()) {
    if (end_of_header == std::string::npos) return std::nullopt;
    raw.data = path;
    raw.offset = end_of_header;
  } else {
    if (data_file == "LIST" || data_file.find_first_of(" %") != std::string::npos)
      return std::nullopt;
    raw.data = fs::path(data_file).is_absolute() ? fs::path(data_file)
                                                 : fs::path(path).parent_path() / data_file;
  }
  const auto needed = static_cast<std::uintmax_t>(io.GetImageSizeInBytes());
  std::error_code ec;
  const std::uintmax_t have = fs::file_size(raw.data, ec);
  if (ec) return std::nullopt;
  if (byte_skip == -1) {  // the voxels end the file
    if (have < needed) return std::nullopt;
    raw.offset = have - needed;
  } else {
    raw.offset += static_cast<std::uintmax_t>(byte_skip);
  }
  return raw;
}

template <typename S>
void convert_plane(const char* bytes, std::size_t count, bool swap, float* out) {
  for (std::size_t i = 0; i < count; ++i) {
    char b[sizeof(S)];
    std::memcpy(b, bytes + i * sizeof(S), sizeof(S));
    if (swap) std::reverse(b, b + sizeof(S));
    S value;
    std::memcpy(&value, b, sizeof(S));
    out[i] = static_cast<float>(value);
  }
}

using Convert = void (*)(const char*, std::size_t, bool, float*);

// The conversion of a file's voxel type to float (fvr::Error for one fvr does not read).
Convert converter(const itk::ImageIOBase& io, const std::string& path) {
  static const std::map<std::string, Convert> by_type = {
      {"uint8", &convert_plane<std::uint8_t>},   {"int8", &convert_plane<std::int8_t>},
      {"uint16", &convert_plane<std::uint16_t>}, {"int16", &convert_plane<std::int16_t>},
      {"uint32", &convert_plane<std::uint32_t>}, {"int32", &convert_plane<std::int32_t>},
      {"uint64", &convert_plane<std::uint64_t>}, {"int64", &convert_plane<std::int64_t>},
      {"float32", &convert_plane<float>},        {"float64", &convert_plane<double>}};
  const auto convert = by_type.find(component_type_name(io));
  if (convert == by_type.end())
    throw Error("cannot read '" + path + "': its voxel type is not supported");
  return convert->second;
}

// Planes z_first .. z_first + z_count - 1 of a raw NRRD into `out` (voxels as float).
void read_raw_nrrd_planes(const std::string& path, const RawNrrd& raw, const itk::ImageIOBase& io,
                          std::int64_t z_first, std::int64_t z_count, float* out) {
  const Convert convert = converter(io, path);
  const std::size_t plane = io.GetDimensions(0) * io.GetDimensions(1);
  const std::size_t bytes_per_voxel = io.GetComponentSize();
  require_bytes(path, raw.data, raw.offset + static_cast<std::uintmax_t>(io.GetImageSizeInBytes()));
  std::ifstream in(raw.data, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(raw.offset + z_first * plane * bytes_per_voxel));
  const bool big = io.GetByteOrder() == itk::IOByteOrderEnum::BigEndian;
  const bool swap = big != (std::endian::native == std::endian::big);
  std::vector<char> buffer(plane * bytes_per_voxel);
  for (std::int64_t z = 0; z < z_count; ++z) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    if (!in) throw Error("cannot read '" + path + "': " + raw.data.string() + " ends early");
    convert(buffer.data(), plane, swap, out + z * plane);
  }
}

}  // namespace

VolumeInfo read_volume_info(const std::string& path) {
  ensure_itk_ready();
  check_exists(path);
  CaptureCerr printed;
  try {
    return fs::is_directory(path) ? read_dicom_info(path) : read_file_info(path);
  } catch (const itk::ExceptionObject& e) {
    throw Error("cannot read '" + path + "': " + short_description(e, printed.text()));
  }
}

namespace {

// A stack whose third axis has no spacing (RELION's): ITK's reader refuses to make an image
// of it, so its ImageIO reads the voxels (byte order its own) and they are converted here.
Volume read_through_io(itk::ImageIOBase& io, const VolumeInfo& info, const std::string& path) {
  const Convert convert = converter(io, path);
  itk::ImageIORegion region(3);
  for (unsigned a = 0; a < 3; ++a) {
    region.SetIndex(a, 0);
    region.SetSize(a, io.GetDimensions(a));
  }
  io.SetIORegion(region);
  std::vector<char> bytes(static_cast<std::size_t>(io.GetImageSizeInBytes()));
  io.Read(bytes.data());
  Volume v(info.size, {info.spacing[0], info.spacing[1], 1.0}, info.origin);
  convert(bytes.data(), v.data.size(), false, v.data.data());
  return v;
}

Volume read_voxels(const std::string& path, std::size_t max_bytes, bool stack) {
  ensure_itk_ready();
  check_exists(path);
  CaptureCerr printed;
  try {
    // Step 1: header only; refuse early.
    if (fs::is_directory(path)) {
      SeriesReader::Pointer reader;
      check_readable(read_dicom_info(path, &reader), max_bytes);
      // Step 2: the slices, sorted by GDCMSeriesFileNames, stacked by ImageSeriesReader.
      reader->Update();
      return to_volume(reader->GetOutput());
    }
    itk::ImageIOBase::Pointer io;
    const VolumeInfo info = read_file_info(path, &io);
    check_readable(info, max_bytes, 1, stack);
    check_complete(*io, path);
    if (stack && !(info.spacing[2] > 0)) return read_through_io(*io, info, path);
    // Step 2: the voxels, converted to float by ITK (NIfTI scaling applied).
    auto reader = itk::ImageFileReader<FloatImage3>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->Update();
    Volume v = to_volume(reader->GetOutput());
    v.spacing = info.spacing;  // the header's own (MRC: in double)
    return v;
  } catch (const itk::ExceptionObject& e) {
    throw Error("cannot read '" + path + "': " + short_description(e, printed.text()));
  } catch (const std::bad_alloc&) {
    throw Error("cannot read '" + path + "': out of memory");
  }
}

}  // namespace

Volume read_volume(const std::string& path, std::size_t max_bytes) {
  return read_voxels(path, max_bytes, false);
}

Volume read_stack_voxels(const std::string& path, std::size_t max_bytes) {
  return read_voxels(path, max_bytes, true);
}

bool can_read_planes(const std::string& path) {
  ensure_itk_ready();
  if (!fs::is_regular_file(path)) return false;
  CaptureCerr printed;
  try {
    itk::ImageIOBase::Pointer io;
    const VolumeInfo info = read_file_info(path, &io);
    return info.components == 1 && info.dimensions == 3 &&
           (io->CanStreamRead() || raw_nrrd(path, *io));
  } catch (const itk::ExceptionObject&) {
    return false;
  } catch (const Error&) {
    return false;
  }
}

VolumeSlab read_volume_planes(const std::string& path, std::int64_t z_first, std::int64_t z_count,
                              std::size_t max_bytes) {
  ensure_itk_ready();
  check_exists(path);
  CaptureCerr printed;
  try {
    // Step 1: header only; refuse early.
    itk::ImageIOBase::Pointer io;
    const VolumeInfo info = read_file_info(path, &io);
    check_readable(info, std::numeric_limits<std::size_t>::max());  // 3-D, scalar, spacing
    if (z_first < 0 || z_count < 0 || z_first + z_count > info.size[2])
      throw UsageError("planes " + std::to_string(z_first) + " + " + std::to_string(z_count) +
                       " outside the volume's " + std::to_string(info.size[2]));
    // (ITK's buffer of the planes and their copy)
    const double bytes = 4.0 * static_cast<double>(info.size[0] * info.size[1]) * z_count;
    require_memory(2 * bytes, max_bytes, std::to_string(z_count) + " planes of '" + path + "'");
    check_complete(*io, path);
    VolumeSlab slab;
    slab.geometry.size = info.size;
    slab.geometry.spacing = info.spacing;
    slab.geometry.origin = info.origin;
    slab.geometry.direction = info.direction;
    slab.z_first = z_first;
    slab.z_count = z_count;
    if (z_count == 0) return slab;
    // Step 2: the geometry as ITK's reader gives it
    auto reader = itk::ImageFileReader<FloatImage3>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->UpdateOutputInformation();
    FloatImage3* image = reader->GetOutput();
    VolumeInfo geo;
    copy_geometry(image, geo);
    slab.geometry.size = geo.size;
    slab.geometry.origin = geo.origin;
    slab.geometry.direction = geo.direction;
    // (the spacing the header's own, as read_volume keeps it: MRC's in double)
    slab.data.resize(static_cast<std::size_t>(bytes / 4));
    if (const auto raw = raw_nrrd(path, *io)) {
      // Step 3: a raw NRRD's planes, their bytes alone
      read_raw_nrrd_planes(path, *raw, *io, z_first, z_count, slab.data.data());
      return slab;
    }
    // Step 3: the planes' region alone (ITK streams it where the format allows; otherwise its
    // reader reads the whole file and keeps the region)
    auto region = image->GetLargestPossibleRegion();
    region.SetIndex(2, region.GetIndex(2) + z_first);
    region.SetSize(2, static_cast<itk::SizeValueType>(z_count));
    image->SetRequestedRegion(region);
    reader->Update();
    if (image->GetBufferedRegion() == region) {
      std::copy_n(image->GetBufferPointer(), slab.data.size(), slab.data.begin());
    } else {  // the reader kept more than the planes
      auto out = slab.data.begin();
      for (itk::ImageRegionConstIterator<FloatImage3> it(image, region); !it.IsAtEnd(); ++it)
        *out++ = it.Get();
    }
    return slab;
  } catch (const itk::ExceptionObject& e) {
    throw Error("cannot read '" + path + "': " + short_description(e, printed.text()));
  } catch (const std::bad_alloc&) {
    throw Error("cannot read '" + path + "': out of memory");
  }
}

std::vector<Volume> read_volume_channels(const std::string& path, std::size_t max_bytes) {
  // Step 1: the header decides; scalar volumes are read as read_volume reads them.
  const VolumeInfo info = read_volume_info(path);
  if (info.components == 1) {
    std::vector<Volume> one;
    one.push_back(read_volume(path, max_bytes));
    return one;
  }
  CaptureCerr printed;
  try {
    check_readable(info, max_bytes, 3);
    if (fs::is_directory(path))
      throw Error("cannot read '" + path +
                  "': 3-component (colour) DICOM series are not supported; convert the series "
                  "to a single file");
    itk::ImageIOBase::Pointer io;
    const VolumeInfo header = read_file_info(path, &io);
    check_complete(*io, path);
    // Step 2: the voxels as interleaved float components (ITK converts RGB and vector pixels).
    auto reader = itk::ImageFileReader<VectorImage3>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->Update();
    auto channels = to_volumes(reader->GetOutput());
    for (auto& c : channels) c.spacing = header.spacing;
    return channels;
  } catch (const itk::ExceptionObject& e) {
    throw Error("cannot read '" + path + "': " + short_description(e, printed.text()));
  } catch (const std::bad_alloc&) {
    throw Error("cannot read '" + path + "': out of memory");
  }
}

}  // namespace fvr::io
