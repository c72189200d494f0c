// The source flags of a command (a file, a DICOM folder or a built-in phantom, and what is
// done to its voxels), wired to io::SourceOptions; errors worded with the flags' names.
#include <cmath>

#include "commands.h"
#include "fvr/error.h"
#include "parse.h"

namespace fvr::cli {

namespace {

// io's message for NaN voxels, with the flag that fixes them.
[[noreturn]] void reword(const io::NonFiniteVoxels& e) {
  throw Error(std::string(e.what()) + "; pass --nan-as VALUE to replace them");
}

io::SourceProgress progress_of(Progress& progress) {
  return [&progress](const std::string& stage, double f) { progress.update(stage, f); };
}

}  // namespace

void add_source_options(CLI::App& cmd, SourceArgs& a) {
  cmd.add_option("input", a.input,
                 "Volume file (.nrrd .nhdr .mha .mhd .nii .nii.gz .vtk .mrc .map .rec .mrcs .tif "
                 ".tiff) or DICOM folder");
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

io::SourceOptions source_options(const SourceArgs& a) {
  if (a.nan_as && !std::isfinite(*a.nan_as)) throw UsageError("--nan-as: value must be finite");
  if (!std::isfinite(a.mu_water) || a.mu_water <= 0)
    throw UsageError("--mu-water: must be a positive number");
  if (a.input.empty() && (a.size_3d < 8 || a.size_3d > 4096))
    throw UsageError("--size-3d: must be between 8 and 4096, got " + std::to_string(a.size_3d));
  io::SourceOptions o;
  o.input = a.input;
  o.phantom = a.phantom;
  o.phantom_size = a.size_3d;
  o.nan_as = a.nan_as;
  o.hu = a.hu;
  o.mu_water = a.mu_water;
  if (a.background == "auto") {
    o.background = io::SourceOptions::Background::border_median;
  } else if (!a.background.empty()) {
    o.background = io::SourceOptions::Background::value;
    o.background_value = parse_number(a.background, "--background");
  }
  return o;
}

Volume load_volume(const SourceArgs& a, Progress& progress, std::string* description) {
  try {
    return io::load_volume(source_options(a), progress_of(progress), description);
  } catch (const io::NonFiniteVoxels& e) {
    reword(e);
  }
}

io::Source load_source(const io::SourceOptions& options, Progress& progress) {
  try {
    return io::load_source(options, progress_of(progress));
  } catch (const io::NonFiniteVoxels& e) {
    reword(e);
  }
}

}  // namespace fvr::cli
