// The spectrum's flags, declared and parsed once for render, bench, backproject and reconstruct:
// --kernel, --kernel-width, --kernel-file, --pad, --tolerance, --precision, --quadrature.
#pragma once

#include <string>

#include "fvr/settings.h"

namespace CLI {
class App;
}

namespace fvr::cli {

struct SpectrumArgs {
  std::string kernel, kernel_file, precision;
  std::string quadrature;  // empty: the spectrum's default
  int kernel_width = 0;
  double pad = 0, tolerance = 0;
};

void add_spectrum_flags(CLI::App& cmd, SpectrumArgs& args);

// The flags as spectrum options, checked (fvr::UsageError for a bad combination or kernel
// file; the values themselves by choose_settings, whose fvr::OptionError main() maps to the
// flag). The threads, the transform and the rest are the command's own.
SpectrumOptions spectrum_options(const SpectrumArgs& args, int threads);

}  // namespace fvr::cli
