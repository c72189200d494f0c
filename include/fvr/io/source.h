// The source of the pipeline (source -> renderer -> sink): the volume read from a file or a
// DICOM folder, or a built-in phantom; its non-finite voxels replaced, CT numbers converted,
// a background subtracted; and its channels: one scalar volume, or three (a 3-component file,
// or a scalar volume mapped through a colour map or transfer function).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fvr/colour.h"
#include "fvr/error.h"
#include "fvr/volume.h"

namespace fvr::io {

struct SourceOptions {
  std::string input;  // a volume file or DICOM folder; empty: the phantom
  std::string phantom = "shepp-logan";
  int phantom_size = 128;  // voxels per side, 8 to 4096

  // What is done to the voxels, in this order:
  std::optional<double> nan_as;  // NaN and infinite voxels become this (finite) value
  bool hu = false;               // Hounsfield units to linear attenuation: mu_water (1 + HU/1000)
  double mu_water = 0.0194;      // per world unit (mm)
  enum class Background { none, value, border_median };
  Background background = Background::none;  // then subtracted: a value or the border median
  double background_value = 0;

  // Colour of a scalar volume: a built-in colour map stretched over its 0.5..99.5 percentile
  // values, or a transfer function (`transfer_function_name` names it in the description).
  // Neither: a 3-component file gives three channels, any other file one.
  std::string colormap;
  std::optional<TransferFunction> transfer_function;
  std::string transfer_function_name;
};

// The volume's channels and what they are, for the user.
struct Source {
  std::vector<Volume> channels;  // one (scalar) or three (red, green, blue), one grid
  std::string description;       // "head.nrrd (256x256x128)", "blobs phantom 64^3"
  std::string colour;            // how the three channels were made; empty for one channel
};

// NaN or infinite voxels and no replacement value: "the volume has 3 NaN or infinite voxels"
// ("the red channel has ..." for a channel of a 3-component file).
class NonFiniteVoxels : public Error {
 public:
  NonFiniteVoxels(const std::string& what, std::int64_t count);
  std::int64_t count() const { return count_; }

 private:
  std::int64_t count_;
};

// Stage and fraction done, for a progress display.
using SourceProgress = std::function<void(const std::string& stage, double fraction)>;

// True when the options make three channels: a colour map or transfer function given, or an
// input whose header says 3 components (header errors count as no: reading reports them).
bool has_colour(const SourceOptions& options);

// Replaces non-finite voxels (or throws NonFiniteVoxels naming `what`), converts CT numbers
// and subtracts the background, as the options say. fvr::UsageError for a non-finite nan_as
// or a mu_water that is not positive.
void prepare_volume(Volume& volume, const SourceOptions& options,
                    const std::string& what = "the volume");

// The scalar volume, read (refusing with fvr::Error what does not fit in the available memory
// or is not a scalar volume; the input's files are protected from being overwritten) or built,
// then prepared. `description` (optional) receives its description.
Volume load_volume(const SourceOptions& options, const SourceProgress& progress = {},
                   std::string* description = nullptr);

// The channels: load_volume's volume, the three prepared channels of a 3-component file, or
// the scalar volume through the colour map or transfer function. fvr::UsageError for an
// unknown colour map.
Source load_source(const SourceOptions& options, const SourceProgress& progress = {});

}  // namespace fvr::io
