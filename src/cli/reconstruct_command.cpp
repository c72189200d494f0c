// fvr reconstruct: a volume from a stack of projections (fvr::reconstruct: direct Fourier
// reconstruction or conjugate gradients on the normal equations).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/reconstruction.h"
#include "json_line.h"
#include "parse.h"
#include "tomography.h"

namespace fvr::cli {

namespace {

constexpr int kMaxIterations = 10000;

struct ReconstructArgs {
  TomographyArgs tomo;
  std::string method = "cg";
  int iterations = 30;
  bool iterations_given = false;
  double tikhonov = 0;
  bool tikhonov_given = false;
  bool nonneg = false;
  bool no_precondition = false;
  std::string gridding = "auto";
  std::string wiener;  // fourier --ctf: the images' SNR, or empty: fitted
  bool json = false;
};

ReconstructionOptions reconstruction_options(const ReconstructArgs& a) {
  ReconstructionOptions o;
  o.method = a.method == "fourier" ? ReconstructionMethod::fourier : ReconstructionMethod::cg;
  if (o.method == ReconstructionMethod::fourier) {
    if (a.tomo.spectrum.quadrature == "gauss")
      throw UsageError(
          "--method fourier grids the lattice's samples; --quadrature gauss is for cg");
    if (a.iterations_given || a.tikhonov_given || a.nonneg || a.no_precondition)
      throw UsageError(
          "--method fourier is one pass; --iterations, --tikhonov, --nonneg and "
          "--no-precondition are for cg");
  }
  if (a.iterations < 1 || a.iterations > kMaxIterations)
    throw UsageError("--iterations: must be 1 to " + std::to_string(kMaxIterations));
  if (!(a.tikhonov >= 0) || !std::isfinite(a.tikhonov))
    throw UsageError("--tikhonov: must be a finite number >= 0");
  o.iterations = a.iterations;
  o.tikhonov = a.tikhonov;
  o.nonnegative = a.nonneg;
  o.precondition = !a.no_precondition;
  o.gridding = parse_fourier_gridding(a.gridding);
  if (!a.wiener.empty()) {
    if (o.method != ReconstructionMethod::fourier || !a.tomo.ctf)
      throw UsageError("--wiener weighs the images of --method fourier --ctf");
    if (a.wiener != "fit") {
      o.wiener_snr = parse_number(a.wiener, "--wiener");
      if (!(o.wiener_snr > 0) || !std::isfinite(o.wiener_snr))
        throw UsageError("--wiener: '" + a.wiener + "' must be fit or a positive SNR");
    }
  }
  o.spectrum = tomography_spectrum_options(a.tomo);
  return o;
}

// Where the half-sets' Fourier shell correlation first falls below 0.143 (world units; the
// Nyquist frequency's period if it never does), or 0 without one.
double fsc_resolution(const ReconstructionReport& r) {
  if (r.fsc.empty()) return 0;
  for (std::size_t i = 1; i < r.fsc.size(); ++i)
    if (r.fsc[i] < 0.143) return 1 / (static_cast<double>(i) * r.fsc_step);
  return 1 / (static_cast<double>(r.fsc.size() - 1) * r.fsc_step);
}

// How the fourier pass gridded: "planes about z" (slice by slice in 2-D) or "3-D"
std::string gridding_name(const ReconstructionReport& r) {
  if (r.tilt_axis < 0) return "3-D";
  return std::string("planes about ") + "xyz"[r.tilt_axis];
}

void run(const ReconstructArgs& a) {
  // Every flag and input checked, the stack read
  ReconstructionOptions options = reconstruction_options(a);
  Progress progress(a.tomo.quiet);
  const TomographyInput in = load_tomography(a.tomo, false, progress);
  options.spectrum.progress = [&](const std::string& stage, double f) {
    progress.update(stage, f);
  };
  options.progress = [&](int iteration, double residual) {
    if (a.json) {
      std::printf("%s\n", json_line({{"iteration", iteration}, {"residual", residual}}).c_str());
      std::fflush(stdout);
    }
    progress.update("iterating", static_cast<double>(iteration) / a.iterations);
  };

  // The reconstruction, written once complete
  ReconstructionReport report;
  options.ctfs = in.ctfs;
  const Volume volume = reconstruct(in.grid, in.views, in.images, options, &report);
  io::write_volume(volume, a.tomo.output);

  const double residual = report.residuals.empty() ? NAN : report.residuals.back();
  if (a.json) {
    nlohmann::ordered_json summary = {{"method", to_string(options.method)},
                                      {"iterations", report.iterations},
                                      {"preconditioned", report.preconditioned},
                                      {"gridding", gridding_name(report)},
                                      {"views", in.views.size()},
                                      {"grid", {in.grid.size[0], in.grid.size[1], in.grid.size[2]}},
                                      {"seconds", rounded(progress.seconds(), 3)},
                                      {"output", a.tomo.output}};
    if (std::isfinite(residual)) summary["residual"] = residual;
    if (!report.fsc.empty()) summary["fsc_0.143"] = rounded(fsc_resolution(report), 3);
    std::printf("%s\n", json_line(summary).c_str());
  }
  const Settings& s = report.settings;
  char line[1024];
  std::snprintf(line, sizeof line,
                "reconstructed %s onto %lldx%lldx%lld by %s%s (%s w=%d, pad %.2g, %s, %s) in "
                "%.2f s -> %s",
                in.description.c_str(), static_cast<long long>(in.grid.size[0]),
                static_cast<long long>(in.grid.size[1]), static_cast<long long>(in.grid.size[2]),
                to_string(options.method).c_str(),
                options.method == ReconstructionMethod::cg
                    ? (std::string(report.preconditioned ? ", preconditioned" : "") + ", " +
                       std::to_string(report.iterations) + " iterations, residual " +
                       std::to_string(residual))
                          .c_str()
                    : "",
                to_string(s.kernel).c_str(), s.width, s.oversampling,
                to_string(s.precision).c_str(), gridding_name(report).c_str(), progress.seconds(),
                a.tomo.output.c_str());
  progress.summary(line);
  if (!report.fsc.empty()) {
    std::snprintf(line, sizeof line,
                  "half-set FSC below 0.143 from a period of %.3g (Å for particles)",
                  fsc_resolution(report));
    progress.summary(line);
  }
}

}  // namespace

void add_reconstruct_command(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  auto* cmd = app.add_subcommand("reconstruct", "Reconstruct a volume from a stack of projections");
  add_tomography_options(*cmd, args->tomo);
  cmd->add_option("--method", args->method,
                  "fourier (direct Fourier reconstruction) or cg (least squares, default)")
      ->check(CLI::IsMember({"fourier", "cg"}));
  cmd->add_option("--iterations", args->iterations, "cg: iterations (default 30)")
      ->each([args](const std::string&) { args->iterations_given = true; });
  cmd->add_option("--tikhonov", args->tikhonov, "cg: regularisation lambda >= 0 (default 0)")
      ->each([args](const std::string&) { args->tikhonov_given = true; });
  cmd->add_flag("--nonneg", args->nonneg,
                "cg: keep the volume >= 0 (projected gradient steps, FISTA)");
  cmd->add_flag("--no-precondition", args->no_precondition,
                "cg: plain CGLS, without the plane-density preconditioner (the same solution, "
                "reached in more iterations; --nonneg's steps are never preconditioned)");
  cmd->add_option("--gridding", args->gridding,
                  "fourier (and cg's start): auto (plane by plane in 2-D when every view turns "
                  "about one grid axis and the images' rows lie on its planes, else 3-D; "
                  "default) or 3d")
      ->check(CLI::IsMember({"auto", "3d"}));
  cmd->add_option("--wiener", args->wiener,
                  "fourier --ctf: the images' spectral signal-to-noise ratio for the Wiener "
                  "term, one value for every frequency, or fit (default: per frequency shell "
                  "from the Fourier shell correlation of the even and the odd particles)");
  cmd->add_flag("--json", args->json,
                "One JSON line per iteration {\"iteration\": i, \"residual\": r} and a summary "
                "line on stdout");
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
