#include "spectrum_flags.h"

#include <CLI/CLI.hpp>

#include "commands.h"
#include "fvr/error.h"
#include "parse.h"

namespace fvr::cli {

void add_spectrum_flags(CLI::App& cmd, SpectrumArgs& a) {
  cmd.add_option("--kernel", a.kernel,
                 "nearest, trilinear, hamming-sinc, pocs or kaiser-bessel (default)");
  cmd.add_option("--kernel-width", a.kernel_width, "Kernel width in spectrum samples");
  cmd.add_option("--kernel-file", a.kernel_file,
                 "A filter made by fvr filter design (FILTER.json)");
  cmd.add_option("--pad", a.pad,
                 "Zero-padding (oversampling) factor (default 1.5 for Kaiser-Bessel of width 5 "
                 "or more, else 2)");
  cmd.add_option("--tolerance", a.tolerance,
                 "Pick kernel, width, padding and precision to meet this relative error");
  cmd.add_option("--precision", a.precision, "float or double")
      ->check(CLI::IsMember({"float", "double"}));
  cmd.add_option("--quadrature", a.quadrature,
                 "gauss (default: Gauss-Legendre nodes over the slice, exact to the tolerance "
                 "at a cost set by the geometry) or lattice (the paper's samples at a fixed "
                 "period, exact on band-limited volumes only)")
      ->check(CLI::IsMember({"lattice", "gauss"}));
}

SpectrumOptions spectrum_options(const SpectrumArgs& a, int threads) {
  check_threads(threads);
  SpectrumOptions o;
  if (!a.kernel.empty()) o.kernel = parse_kernel_type(a.kernel);
  o.kernel_width = a.kernel_width;
  o.oversampling = a.pad;
  check_kernel_choice(a.tolerance, a.kernel);
  o.tolerance = a.tolerance;
  if (a.precision == "float") o.precision = Precision::single;
  if (a.precision == "double") o.precision = Precision::double_;
  if (!a.quadrature.empty())
    o.quadrature = a.quadrature == "gauss" ? Quadrature::gauss : Quadrature::lattice;
  o.threads = threads;
  if (!a.kernel_file.empty()) {
    if (!a.kernel.empty() || a.tolerance > 0 || a.kernel_width > 0)
      throw UsageError(
          "--kernel-file gives the kernel; leave out --kernel, --kernel-width, --tolerance");
    auto [kernel, sigma] = read_kernel_file(a.kernel_file);
    o.custom_kernel = kernel;
    if (a.pad == 0) o.oversampling = sigma;
  }
  (void)choose_settings(o);  // its errors before any file is read
  return o;
}

}  // namespace fvr::cli
