// fvr filter design | report: the paper's filter design (POCS, sections 5.2.2-5.2.3) and its
// filter-performance study (figure 10).
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "blob_cases.h"
#include "commands.h"
#include "fvr/error.h"
#include "fvr/filter_design.h"
#include "fvr/spectrum.h"
#include "fvr/io/volume_io.h"
#include "parse.h"

namespace fvr::cli {

namespace {

// Writes text through a temporary file and a rename (no partial output).
void write_text(const std::string& path, const std::string& text) {
  io::write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw Error("cannot write '" + path + "'");
  });
}

// Draws curves with gnuplot (a PNG), failing clearly when it is not installed.
void plot(const std::string& path, const std::string& script) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0)
    throw Error("--plot needs gnuplot (apt-get install gnuplot-nox)");
  io::write_atomically(path, [&](const std::string& tmp) {
    const std::string full =
        "set terminal pngcairo size 900,640 font ',11'\nset output '" + tmp + "'\n" + script;
    FILE* pipe = popen("gnuplot", "w");
    if (!pipe) throw Error("cannot run gnuplot");
    std::fputs(full.c_str(), pipe);
    if (pclose(pipe) != 0) throw Error("gnuplot failed to draw '" + path + "'");
  });
}

struct DesignArgs {
  std::string method = "pocs";
  int width = 4;
  int iterations = 20000;
  double pad = 1.0;
  std::string output, plot_path;
};

void run_design(const DesignArgs& a) {
  if (a.output.empty()) throw UsageError("filter design: -o FILTER.json is required");
  if (!(a.pad >= 0) || !std::isfinite(a.pad)) throw UsageError("--pad: must be 0 or more");
  const double sigma = 1 + a.pad;
  nlohmann::json j;
  Kernel kernel(KernelType::hamming_sinc, a.width, sigma);
  if (a.method == "pocs") {
    const PocsDesign d = design_pocs(a.width, sigma, a.iterations);
    kernel = Kernel::from_cosines(a.width, sigma, d.period, d.cosines);
    j["iterations"] = d.iterations;
    j["residuals"] = d.residuals;
    j["period"] = d.period;
    j["cosines"] = d.cosines;
  }
  j["method"] = a.method;
  j["width"] = a.width;
  j["padding"] = a.pad;
  // Taps, spatial response, premultiplication function
  nlohmann::json taps = nlohmann::json::array(), response = nlohmann::json::array(),
                 premultiply = nlohmann::json::array();
  for (int i = 0; i <= 16 * a.width; ++i) {
    const double u = -0.5 * a.width + i / 16.0;
    taps.push_back({u, kernel(u)});
  }
  const double peak = kernel.spatial(0);
  for (int i = 0; i <= 128; ++i) response.push_back({i / 128.0, kernel.spatial(i / 128.0) / peak});
  for (int i = 0; i <= 64; ++i) {
    const double x = 0.5 / sigma * i / 64.0;
    premultiply.push_back({x, peak / kernel.spatial(x)});
  }
  j["taps"] = taps;
  j["spatial_response"] = response;
  j["premultiplication"] = premultiply;
  write_text(a.output, j.dump(1) + "\n");

  if (!a.plot_path.empty()) {
    // The paper's figures 8 and 9: the filter and its spatial response
    std::ostringstream s;
    s << "set multiplot layout 1,2 title '" << a.method << " filter, width " << a.width
      << ", padding " << a.pad << "'\nset grid\nset xlabel 'offset (spectrum samples)'\n"
      << "plot '-' with lines lw 2 title 'filter K(u)'\n";
    for (const auto& t : taps) s << t[0].get<double>() << " " << t[1].get<double>() << "\n";
    s << "e\nset xlabel 'position (cycles per padded sample)'\nset logscale y\n"
      << "set arrow from " << 0.5 / sigma << ", graph 0 to " << 0.5 / sigma
      << ", graph 1 nohead dt 2\nset arrow from " << 1 - 0.5 / sigma << ", graph 0 to "
      << 1 - 0.5 / sigma << ", graph 1 nohead dt 3\n"
      << "plot '-' with lines lw 2 title '|spatial response|'\n";
    for (const auto& r : response)
      s << r[0].get<double>() << " " << std::max(1e-12, std::abs(r[1].get<double>())) << "\n";
    s << "e\nunset multiplot\n";
    plot(a.plot_path, s.str());
  }
  std::fprintf(stderr, "fvr: %s filter, width %d, padding %g -> %s\n", a.method.c_str(), a.width,
               a.pad, a.output.c_str());
}

struct ReportArgs {
  std::string output, plot_path;
  bool quick = false;
};

void run_report(const ReportArgs& a) {
  const auto cs = cases::blob_cases();
  struct Row {
    KernelType kernel;
    int width;
    double pad;
    bool premultiplied;
    double error;
  };
  std::vector<Row> rows;
  const KernelType kernels[] = {KernelType::trilinear, KernelType::hamming_sinc, KernelType::pocs,
                                KernelType::kaiser_bessel};
  for (double pad : {0.0, 0.1, 1.0})
    for (bool pre : {true, false})
      for (KernelType k : kernels)
        for (int w = 2; w <= (a.quick ? 3 : 8); ++w) {
          if (k == KernelType::trilinear && w != 2) continue;
          SpectrumOptions opt;
          opt.kernel = k;
          opt.kernel_width = w;
          opt.oversampling = 1 + pad;
          opt.premultiply = pre;
          rows.push_back({k, w, pad, pre, cases::worst_blob_error(cs, opt)});
          if (isatty(2)) std::fprintf(stderr, "\rfvr: %zu settings measured", rows.size());
        }
  std::fprintf(stderr, "\n");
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
  if (a.output.empty())
    std::fputs(md.str().c_str(), stdout);
  else
    write_text(a.output, md.str());
  if (!a.plot_path.empty()) {
    // The paper's figure 10: error (grey levels) against filter size
    std::ostringstream s;
    s << "set logscale y\nset format y '%g'\nset grid\nset xlabel 'filter width m (m^3 taps)'\n"
      << "set ylabel 'max error, 8-bit grey levels'\n"
      << "set key outside bottom center horizontal maxrows 4 font ',9'\n"
      << "set arrow from graph 0, first 1 to graph 1, first 1 nohead dt 2\nplot ";
    std::vector<std::string> blocks;
    for (double pad : {0.0, 1.0})
      for (bool pre : {true, false})
        for (KernelType k : kernels) {
          std::ostringstream data;
          for (const Row& r : rows)
            if (r.kernel == k && r.pad == pad && r.premultiplied == pre)
              data << r.width << " " << 255 * r.error << "\n";
          if (data.str().empty()) continue;
          if (!blocks.empty()) s << ", ";
          s << "'-' with linespoints " << (pre ? "lw 2" : "dt 2") << " title '" << to_string(k)
            << ", pad " << 100 * pad << "%" << (pre ? "" : ", no premult") << "'";
          blocks.push_back(data.str() + "e\n");
        }
    s << "\n";
    for (const auto& b : blocks) s << b;
    plot(a.plot_path, s.str());
  }
}

}  // namespace

void add_filter_command(CLI::App& app) {
  auto* filter = app.add_subcommand("filter", "Design resampling filters and measure them");
  filter->require_subcommand(1);

  auto design = std::make_shared<DesignArgs>();
  auto* d = filter->add_subcommand("design", "Design a filter (POCS or Hamming-windowed sinc)");
  d->add_option("--method", design->method, "pocs or hamming-sinc")
      ->check(CLI::IsMember({"pocs", "hamming-sinc"}))
      ->capture_default_str();
  d->add_option("--width", design->width, "Filter width m (m^3 taps)")->capture_default_str();
  d->add_option("--iterations", design->iterations, "POCS iterations at most")
      ->capture_default_str();
  d->add_option("--pad", design->pad, "Zero padding Zp (0.1 = 10%, 1 = 100%)")
      ->capture_default_str();
  d->add_option("-o,--output", design->output, "Filter file (.json)");
  d->add_option("--plot", design->plot_path, "Draw the filter and its spatial response (PNG)");
  d->callback([design] { run_design(*design); });

  auto report = std::make_shared<ReportArgs>();
  auto* r = filter->add_subcommand("report", "Aliasing error against filter size (figure 10)");
  r->add_option("-o,--output", report->output, "Markdown table (default: stdout)");
  r->add_option("--plot", report->plot_path, "Error against filter size (PNG)");
  r->add_flag("--quick", report->quick, "Widths 2 and 3 only");
  r->callback([report] { run_report(*report); });
}

// Reads a filter written by fvr filter design (render --kernel-file): the kernel and the
// oversampling (1 + padding) it was designed for.
std::pair<Kernel, double> read_kernel_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read '" + path + "': no such file or directory");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw UsageError("'" + path + "' is not a filter file (not JSON)");
  }
  try {
    const std::string method = j.at("method").get<std::string>();
    const int width = j.at("width").get<int>();
    const double sigma = 1 + j.at("padding").get<double>();
    if (method == "pocs")
      return {Kernel::from_cosines(width, sigma, j.at("period").get<double>(),
                                   j.at("cosines").get<std::vector<double>>()),
              sigma};
    if (method == "hamming-sinc") return {Kernel(KernelType::hamming_sinc, width, sigma), sigma};
    throw UsageError("'" + path + "': unknown filter method '" + method + "'");
  } catch (const nlohmann::json::exception& e) {
    throw UsageError("'" + path + "' is not a filter file (" + std::string(e.what()) + ")");
  }
}

}  // namespace fvr::cli
