// fvr filter design: the paper's filter design (POCS, sections 5.2.2-5.2.3) written as a filter
// file for render --kernel-file. The filter-performance study (figure 10) is tools/filter_report.
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/io/filter_file.h"

namespace fvr::cli {

void add_filter_command(CLI::App& app) {
  auto* filter = app.add_subcommand("filter", "Design resampling filters");
  filter->require_subcommand(1);

  auto design = std::make_shared<io::FilterDesignRequest>();
  auto output = std::make_shared<std::string>();
  auto* d = filter->add_subcommand("design", "Design a filter (POCS or Hamming-windowed sinc)");
  d->add_option("--method", design->method, "pocs or hamming-sinc")
      ->check(CLI::IsMember({"pocs", "hamming-sinc"}))
      ->capture_default_str();
  d->add_option("--width", design->width, "Filter width m (m^3 taps)")->capture_default_str();
  d->add_option("--iterations", design->iterations, "POCS iterations at most")
      ->capture_default_str();
  d->add_option("--pad", design->pad, "Zero padding Zp (0.1 = 10%, 1 = 100%)")
      ->capture_default_str();
  d->add_option("-o,--output", *output, "Filter file (.json)");
  d->callback([design, output] {
    if (output->empty()) throw UsageError("filter design: -o FILTER.json is required");
    if (!(design->pad >= 0) || !std::isfinite(design->pad))
      throw UsageError("--pad: must be 0 or more");
    io::write_filter_file(*design, *output);
    std::fprintf(stderr, "fvr: %s filter, width %d, padding %g -> %s\n", design->method.c_str(),
                 design->width, design->pad, output->c_str());
  });
}

std::pair<Kernel, double> read_kernel_file(const std::string& path) {
  return io::read_filter_file(path);
}

}  // namespace fvr::cli
