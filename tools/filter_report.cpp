// The filter-performance study (paper figure 10): the aliasing error of trilinear,
// Hamming-sinc, POCS and Kaiser-Bessel filters of widths 2-8 at 0%, 10% and 100% padding, with
// and without premultiplication, on the band-limited blob volumes. Prints docs/filters.md's
// table; --data writes the curves for scripts/plot_filters.sh. With --filter FILTER.json it
// writes a designed filter's taps and spatial response instead (figures 8 and 9).
//
//   filter_report [--quick] [-o TABLE.md] [--data CURVES.dat]
//   filter_report --filter FILTER.json --data CURVES.dat
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/io/filter_file.h"
#include "fvr/io/volume_io.h"
#include "fvr/kernel.h"
#include "fvr/spectrum.h"

using namespace fvr;

namespace {

struct Row {
  KernelType kernel;
  int width;
  double pad;
  bool premultiplied;
  double error;
};

constexpr KernelType kKernels[] = {KernelType::trilinear, KernelType::hamming_sinc,
                                   KernelType::pocs, KernelType::kaiser_bessel};

std::vector<Row> measure(bool quick) {
  const auto cs = cases::blob_cases();
  std::vector<Row> rows;
  for (double pad : {0.0, 0.1, 1.0})
    for (bool pre : {true, false})
      for (KernelType k : kKernels)
        for (int w = 2; w <= (quick ? 3 : 8); ++w) {
          if (k == KernelType::trilinear && w != 2) continue;
          SpectrumOptions opt;
          opt.quadrature = Quadrature::lattice;  // the study's figures are the lattice's
          opt.kernel = k;
          opt.kernel_width = w;
          opt.oversampling = 1 + pad;
          opt.premultiply = pre;
          rows.push_back({k, w, pad, pre, cases::worst_blob_error(cs, opt)});
          if (isatty(2))
            std::fprintf(stderr, "\rfilter_report: %zu settings measured", rows.size());
        }
  if (isatty(2)) std::fprintf(stderr, "\n");
  return rows;
}

std::string table(const std::vector<Row>& rows) {
  std::ostringstream md;
  md << "| kernel | width | padding | premultiplied | error | 8-bit grey levels |\n"
     << "|---|---|---|---|---|---|\n";
  char line[160];
  for (const Row& r : rows) {
    std::snprintf(line, sizeof line, "| %s | %d | %.0f%% | %s | %.2e | %.3f |\n",
                  to_string(r.kernel).c_str(), r.width, 100 * r.pad, r.premultiplied ? "yes" : "no",
                  r.error, 255 * r.error);
    md << line;
  }
  return md.str();
}

// Gnuplot data: one block per curve (two blank lines between), its title in a comment line.
std::string curves(const std::vector<Row>& rows) {
  std::ostringstream s;
  for (double pad : {0.0, 1.0})
    for (bool pre : {true, false})
      for (KernelType k : kKernels) {
        std::ostringstream data;
        for (const Row& r : rows)
          if (r.kernel == k && r.pad == pad && r.premultiplied == pre)
            data << r.width << " " << 255 * r.error << "\n";
        if (data.str().empty()) continue;
        s << "# " << to_string(k) << ", pad " << 100 * pad << "%" << (pre ? "" : ", no premult")
          << "\n"
          << data.str() << "\n\n";
      }
  return s.str();
}

// A filter's taps (block 0) and |spatial response| relative to its peak (block 1).
std::string filter_curves(const Kernel& kernel) {
  std::ostringstream s;
  const int w = kernel.width();
  s << "# filter K(u)\n";
  for (int i = 0; i <= 16 * w; ++i) {
    const double u = -0.5 * w + i / 16.0;
    s << u << " " << kernel(u) << "\n";
  }
  s << "\n\n# |spatial response|\n";
  const double peak = kernel.spatial(0);
  for (int i = 0; i <= 128; ++i)
    s << i / 128.0 << " " << std::max(1e-12, std::abs(kernel.spatial(i / 128.0) / peak)) << "\n";
  return s.str();
}

void write_text(const std::string& path, const std::string& text) {
  io::write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw Error("cannot write '" + path + "'");
  });
}

}  // namespace

int main(int argc, char** argv) {
  std::string output, data, filter;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--quick")
      quick = true;
    else if (a == "-o" && has_value)
      output = argv[++i];
    else if (a == "--data" && has_value)
      data = argv[++i];
    else if (a == "--filter" && has_value)
      filter = argv[++i];
    else {
      std::fprintf(stderr,
                   "usage: filter_report [--quick] [-o TABLE.md] [--data CURVES.dat]\n"
                   "       filter_report --filter FILTER.json --data CURVES.dat\n");
      return 2;
    }
  }
  try {
    if (!filter.empty()) {
      if (data.empty()) throw UsageError("--filter needs --data");
      write_text(data, filter_curves(io::read_filter_file(filter).first));
      return 0;
    }
    const auto rows = measure(quick);
    if (output.empty())
      std::fputs(table(rows).c_str(), stdout);
    else
      write_text(output, table(rows));
    if (!data.empty()) write_text(data, curves(rows));
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "filter_report: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "filter_report: %s\n", e.what());
    return 1;
  }
}
