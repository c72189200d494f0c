// What fvr backproject and fvr reconstruct share: a stack and its view list read and checked
// against each other, the volume grid (--like, --grid, or one derived from the stack), and the
// kernel flags of render.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/image.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "progress.h"
#include "spectrum_flags.h"

namespace fvr::cli {

struct TomographyArgs {
  std::string stack, geometry, output;
  std::string like, grid, spacing, origin;
  SpectrumArgs spectrum;
  bool ctf = false;         // apply the STAR file's CTFs
  bool phase_flip = false;  // with ctf: the images carry |CTF|
  int threads = 0;
  bool quiet = false;
};

// The stack, --geometry, -o, grid, kernel, -q and --threads flags.
void add_tomography_options(CLI::App& cmd, TomographyArgs& args);

struct TomographyInput {
  VolumeGeometry grid;
  std::vector<View> views;
  std::vector<Image> images;
  std::vector<Ctf> ctfs;    // --ctf: one per view
  std::string description;  // "180 views of 64x64 (stack.nrrd)"
};

// The kernel flags as spectrum options (fvr::UsageError for a bad value or combination).
SpectrumOptions tomography_spectrum_options(const TomographyArgs& args);

// Checks every flag and the output path, then reads the view list and the stack, refusing
// (fvr::Error, exit 1) a stack whose size, pixel spacing or view count disagrees with the view
// list, non-finite pixels and a grid too large for memory; fvr::UsageError (exit 2) for a bad
// or missing grid flag. `grid_required`: one of --like and --grid must be given; otherwise
// the default grid is a cube of max(W, H) voxels of the pixel spacing, centred on the views'
// mean centre (on the origin's side when the list gives no centres: origin 0).
TomographyInput load_tomography(const TomographyArgs& args, bool grid_required, Progress& progress);

// The same for RELION particles (--geometry FILE.star): their views of the grid (RELION's own
// without --like or --grid), their images from the stack given or the stacks their names give.
// fvr::Error for an image beyond its stack, a stack of another image size, a file without
// image or pixel size.
TomographyInput load_particles(const TomographyArgs& args, Progress& progress);

}  // namespace fvr::cli
