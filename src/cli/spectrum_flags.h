// The numerical flags render, backproject and reconstruct share (--kernel, --kernel-width,
// --pad, --tolerance, --precision, --threads, --kernel-file) as spectrum options, checked.
#pragma once

#include <cmath>
#include <string>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"
#include "parse.h"

namespace fvr::cli {

template <typename Args>
SpectrumOptions spectrum_flags(const Args& a) {
  SpectrumOptions o;
  if (!a.kernel.empty()) o.kernel = parse_kernel_type(a.kernel);
  if (a.kernel_width < 0) throw UsageError("--kernel-width: must be positive");
  o.kernel_width = a.kernel_width;
  if (a.pad != 0 && !(a.pad >= 1)) throw UsageError("--pad: the padding factor must be at least 1");
  o.oversampling = a.pad;
  if (!(a.tolerance >= 0) || !std::isfinite(a.tolerance))
    throw UsageError("--tolerance: must be a positive number");
  check_kernel_choice(a.tolerance, a.kernel);
  o.tolerance = a.tolerance;
  if (a.precision == "float") o.precision = Precision::single;
  if (a.precision == "double") o.precision = Precision::double_;
  o.threads = a.threads;
  if (!a.kernel_file.empty()) {
    if (!a.kernel.empty() || a.tolerance > 0 || a.kernel_width > 0)
      throw UsageError(
          "--kernel-file gives the kernel; leave out --kernel, --kernel-width, --tolerance");
    auto [kernel, sigma] = read_kernel_file(a.kernel_file);
    o.custom_kernel = kernel;
    if (a.pad == 0) o.oversampling = sigma;
  }
  return o;
}

}  // namespace fvr::cli
