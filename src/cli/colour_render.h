// fvr render in colour (paper section 6): three projections, one per channel, written as one
// colour image. Called by render_command.cpp once the flags are validated.
#pragma once

#include <string>

#include "commands.h"
#include "fvr/filter.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/io/image_output.h"

namespace fvr::cli {

// Everything render has resolved from its flags, for the colour path.
struct ColourRequest {
  SourceArgs source;
  std::string colormap;  // a built-in map for a scalar volume (--colormap)
  std::string tf_path;   // a JSON transfer function file for a scalar volume (--tf)
  ViewRequest view;
  SpectrumOptions spectrum;  // the same for the three channels
  ProjectOptions project;
  std::string filter;  // --filter text, parsed again with the volume's default cut-off
  bool raysum = false;
  int threads = 0;
  io::OutputOptions output;
  std::string output_path;  // a frame pattern with --orbit
  int orbit = 0;
  bool quiet = false;
};

// True when render goes the colour way: --colormap or --tf given, or an input file whose
// header says 3 components (RGB colour or 3-vector). Header errors count as "no": the scalar
// path then reports them as it always has.
bool wants_colour(const std::string& colormap, const std::string& tf_path,
                  const std::string& input);

// Loads the channels (a 3-component file, or a scalar volume mapped through the transfer
// function), builds one spectrum per channel, renders the view or the orbit and writes colour
// images with io::write_colour_image. Throws fvr::UsageError for an unknown colour map, a
// malformed transfer function, or --colormap/--tf with a 3-component input; fvr::Error for a
// missing or unreadable --tf file and whatever loading and rendering refuse.
void render_colour(const ColourRequest& request);

}  // namespace fvr::cli
