// Reading and writing volumes with ITK: every single-file format ITK reads, and DICOM series.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fvr/volume.h"

namespace fvr::io {

// What a file holds, read from its header without loading the voxels.
struct VolumeInfo {
  std::string path;
  std::string format;          // e.g. "NRRD", "NIfTI", "MetaImage", "VTK", "DICOM series"
  int dimensions = 0;          // as stored
  int components = 0;          // 1 for scalar images
  std::string component_type;  // e.g. "uint16", "float32"
  std::array<std::int64_t, 3> size{0, 0, 0};
  Vec3 spacing{1, 1, 1};
  Vec3 origin{0, 0, 0};
  Mat3 direction;
  int slice_count = 0;  // DICOM series only: files in the series
};

// Reads the header of a file, or of the first series in a DICOM folder. MRC/CCP4 files (.mrc
// .map .rec .mrcs) give their voxel size (angstroms) as cell length / samples per axis. Throws
// fvr::Error (missing file, unknown format, unreadable header) with a message naming the path.
VolumeInfo read_volume_info(const std::string& path);

// Reads a 3-D scalar volume of any pixel type, converted to float32. A folder is read as a
// DICOM series, slices sorted by position. Refuses, with fvr::Error: a missing path, a
// corrupt or truncated file, a 2-D image, a multi-component (RGB, vector) image, zero or
// negative spacing, and a volume larger than `max_bytes` of float32 (checked before the
// voxels are allocated; the message says how much it needs).
Volume read_volume(const std::string& path, std::size_t max_bytes);
// A stack's voxels, as read_volume reads a volume's, but its third axis counts images: its
// spacing is not checked (RELION's stacks have 0 there).
Volume read_stack_voxels(const std::string& path, std::size_t max_bytes);

// Whether read_volume_planes reads a file's planes alone: ITK 5.2 streams them from MetaImage,
// VTK and MRC files, and a raw NRRD with one data file (attached or detached, a byte skip, no
// line skip) holds them at known offsets; not compressed NRRDs, NRRD file lists, NIfTI, TIFF,
// DICOM folders or 3-component files.
bool can_read_planes(const std::string& path);

// Planes z_first .. z_first + z_count - 1 of a scalar volume file, with the whole volume's
// geometry (a slab of a distributed render). Refuses with fvr::Error what does not fit in
// max_bytes; fvr::UsageError for planes outside the volume.
VolumeSlab read_volume_planes(const std::string& path, std::int64_t z_first, std::int64_t z_count,
                              std::size_t max_bytes);

// Reads a scalar volume as one volume, or a 3-component one (RGB colour or 3-vector pixels) as
// three scalar volumes of the same geometry, component 0 first, each converted to float32.
// Refuses, with fvr::Error, what read_volume refuses, except 3 components: other component
// counts, a 3-component DICOM series, and 3 volumes larger than `max_bytes` together.
std::vector<Volume> read_volume_channels(const std::string& path, std::size_t max_bytes);

// Writes a volume (float32) in the format its extension names (.nrrd .nhdr .mha .mhd .nii
// .nii.gz .vtk .mrc .map .rec .mrcs .tif .tiff), atomically. MRC/CCP4 keeps the spacing (as
// cell lengths) and origin but no orientation; multi-page TIFF keeps the x and y spacing only:
// fvr::UsageError for a volume whose geometry the format cannot hold (a direction other than
// the identity; for TIFF also an origin other than 0 or a z spacing other than 1).
void write_volume(const Volume& v, const std::string& path);
// The same for voxels held elsewhere: geometry.voxel_count() floats, x fastest, written from
// where they are (no copy).
void write_volume_data(const VolumeGeometry& geometry, const float* data, const std::string& path);

// Checks, before any work, that write_volume could write a volume of this geometry to `path`:
// fvr::UsageError for an unsupported extension, a geometry the format cannot hold or a
// protected input; fvr::Error for a missing folder.
void check_volume_output(const VolumeGeometry& geometry, const std::string& path);

// The files a volume is read from: the file itself and its detached data files (NRRD
// "data file", MetaImage ElementDataFile, in their single, LIST and numbered forms; Analyze
// .hdr/.img pairs), or every regular file of a folder (a DICOM series). Paths that do not
// exist are left out.
std::vector<std::string> volume_files(const std::string& path);

// Marks files as inputs of this process: write_atomically refuses (fvr::UsageError) to write
// any file that is one of them, also through a link or another name of the same file.
void protect_inputs(const std::vector<std::string>& files);

// Throws fvr::UsageError when `path` exists and is one of the protected inputs.
void check_not_an_input(const std::string& path);

// Writes files through a temporary name in the destination folder and renames them into place
// when complete, so a failure leaves no partial output. `write` receives the temporary path
// (same file name, inside a temporary folder) and may create several files there (a detached
// header and its data file); all of them are moved.
void write_atomically(const std::string& path,
                      const std::function<void(const std::string&)>& write);

// A small text file whole (view lists, STAR files, transfer functions). fvr::Error for a
// missing or unreadable file.
std::string read_text_file(const std::string& path);
// Writes `text` to `path` atomically (write_atomically). fvr::Error for a failed write.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace fvr::io
