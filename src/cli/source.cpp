// Loading the volume for a command: a file, a DICOM folder or a built-in phantom.
#include <cmath>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/phantom.h"
#include "parse.h"

namespace fvr::cli {

void add_source_options(CLI::App& cmd, SourceArgs& a) {
  cmd.add_option("input", a.input,
                 "Volume file (.nrrd .nhdr .mha .mhd .nii .nii.gz .vtk) or DICOM folder");
  cmd.add_option("--phantom", a.phantom,
                 "Built-in phantom when no input: shepp-logan, modified-shepp-logan or blobs")
      ->capture_default_str();
  cmd.add_option("--size-3d", a.size_3d, "Grid size of the phantom")->capture_default_str();
  cmd.add_flag("--hu", a.hu, "Convert CT Hounsfield units to linear attenuation");
  cmd.add_option("--mu-water", a.mu_water, "Attenuation of water per world unit (mm) for --hu")
      ->capture_default_str();
  cmd.add_option("--background", a.background,
                 "Subtract a constant: 'auto' (median of the border voxels) or a value");
  cmd.add_option("--nan-as", a.nan_as, "Replace NaN and infinite voxels by this value");
}

Volume load_volume(const SourceArgs& a, Progress& progress, std::string* description) {
  if (a.nan_as && !std::isfinite(*a.nan_as)) throw UsageError("--nan-as: value must be finite");
  if (!std::isfinite(a.mu_water) || a.mu_water <= 0)
    throw UsageError("--mu-water: must be a positive number");
  Volume vol;
  if (a.input.empty()) {
    // Built-in phantom, refused before allocating when it cannot fit
    if (a.size_3d < 8 || a.size_3d > 4096)
      throw UsageError("--size-3d: must be between 8 and 4096, got " + std::to_string(a.size_3d));
    const double n = a.size_3d;
    require_memory(n * n * n * 4, 0, "a " + std::to_string(a.size_3d) + "^3 phantom");
    progress.update("building phantom", 0);
    vol = make_phantom(a.phantom, a.size_3d);
    if (description) *description = a.phantom + " phantom " + std::to_string(a.size_3d) + "^3";
  } else {
    progress.update("reading", 0);
    io::protect_inputs(io::volume_files(a.input));
    vol = io::read_volume(a.input, available_memory());
    if (description)
      *description = a.input + " (" + std::to_string(vol.size[0]) + "x" +
                     std::to_string(vol.size[1]) + "x" + std::to_string(vol.size[2]) + ")";
  }

  // Non-finite voxels
  if (const auto bad = count_nonfinite(vol); bad > 0) {
    if (!a.nan_as)
      throw Error("the volume has " + std::to_string(bad) +
                  " NaN or infinite voxels; pass --nan-as VALUE to replace them");
    replace_nonfinite(vol, static_cast<float>(*a.nan_as));
  }
  // Units and background
  if (a.hu) hounsfield_to_attenuation(vol, a.mu_water);
  if (!a.background.empty()) {
    const double b =
        a.background == "auto" ? border_median(vol) : parse_number(a.background, "--background");
    subtract(vol, b);
  }
  return vol;
}

}  // namespace fvr::cli
