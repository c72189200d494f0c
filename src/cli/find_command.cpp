// fvr find: feature search by cross-correlation (paper section 7). The template is correlated
// with the volume by FFT and the best local maxima of the map are reported.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include <unistd.h>

#include "commands.h"
#include "fvr/correlate.h"
#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "json_line.h"
#include "parse.h"

namespace fvr::cli {

namespace {

struct FindArgs {
  std::string volume;
  std::string pattern;
  int top = 5;
  bool normalized = false;
  std::optional<double> threshold;
  bool json = false;
  std::string map;
  int threads = 0;
  bool quiet = false;
};

std::string size_text(const std::array<std::int64_t, 3>& n) {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

void check_map_output(const std::string& path) {
  static const char* kinds[] = {".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz", ".vtk"};
  const std::string ext = extension(path);
  if (std::none_of(std::begin(kinds), std::end(kinds), [&](const char* k) { return ext == k; }))
    throw UsageError("--map '" + path +
                     "': unsupported extension (use .nrrd .nhdr .mha .mhd .nii .nii.gz .vtk)");
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
  if (access(parent.empty() ? "." : parent.c_str(), W_OK) != 0)
    throw Error("cannot write '" + path + "': folder is not writable");
}

void print_table(const std::vector<Peak>& peaks) {
  std::printf("%4s %6s %6s %6s %14s %14s %14s %10s\n", "rank", "i", "j", "k", "x", "y", "z",
              "score");
  for (std::size_t r = 0; r < peaks.size(); ++r) {
    const Peak& p = peaks[r];
    std::printf("%4zu %6lld %6lld %6lld %14.6g %14.6g %14.6g %10.6g\n", r + 1,
                static_cast<long long>(p.index[0]), static_cast<long long>(p.index[1]),
                static_cast<long long>(p.index[2]), p.world.x, p.world.y, p.world.z, p.score);
  }
}

void print_json(const std::vector<Peak>& peaks) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const Peak& p : peaks)
    list.push_back({{"index", {p.index[0], p.index[1], p.index[2]}},
                    {"world", {p.world.x, p.world.y, p.world.z}},
                    {"score", p.score}});
  std::printf("%s\n", json_line({{"peaks", list}}).c_str());
}

void run(const FindArgs& a) {
  // Validate the flags before reading anything
  if (a.top < 1) throw UsageError("--top: must be at least 1, got " + std::to_string(a.top));
  check_threads(a.threads);
  if (a.threshold && !std::isfinite(*a.threshold))
    throw UsageError("--threshold: must be a finite number");
  if (!a.map.empty()) check_map_output(a.map);
  const double threshold =
      a.threshold.value_or(a.normalized ? 0.5 : -std::numeric_limits<double>::infinity());

  // Read the volume and the template
  Progress progress(a.quiet);
  progress.update("reading", 0);
  io::protect_inputs(io::volume_files(a.volume));
  io::protect_inputs(io::volume_files(a.pattern));
  const Volume volume = io::read_volume(a.volume, available_memory());
  const Volume pattern = io::read_volume(a.pattern, available_memory());
  if (!a.quiet)
    for (int ax = 0; ax < 3; ++ax)
      if (std::abs(pattern.spacing[ax] - volume.spacing[ax]) > 0.01 * volume.spacing[ax]) {
        progress.summary(
            "warning: the template's spacing differs from the volume's; it is "
            "matched voxel for voxel");
        break;
      }

  // Correlate and pick the peaks
  progress.update("correlating", 0.1);
  const Volume map = cross_correlate(volume, pattern, a.normalized, a.threads, 0);
  std::array<std::int64_t, 3> separation{};
  for (int ax = 0; ax < 3; ++ax) separation[ax] = std::max<std::int64_t>(1, pattern.size[ax] / 2);
  progress.update("finding peaks", 0.9);
  const std::vector<Peak> peaks = find_peaks(map, a.top, threshold, separation);
  if (!a.map.empty()) io::write_volume(map, a.map);

  // Report
  if (a.json)
    print_json(peaks);
  else
    print_table(peaks);
  char line[200];
  std::snprintf(line, sizeof line, "%zu peak%s, %s template in %s volume (%s), %.2f s",
                peaks.size(), peaks.size() == 1 ? "" : "s", size_text(pattern.size).c_str(),
                size_text(volume.size).c_str(), a.normalized ? "normalized" : "raw",
                progress.seconds());
  progress.summary(line);
}

}  // namespace

void add_find_command(CLI::App& app) {
  auto args = std::make_shared<FindArgs>();
  auto* cmd = app.add_subcommand(
      "find", "Find a template in a volume by FFT cross-correlation (best matches first)");
  cmd->add_option("volume", args->volume, "Volume file (any format fvr reads) or DICOM folder")
      ->required();
  cmd->add_option("template", args->pattern, "Template volume, no larger than the volume")
      ->required();
  cmd->add_option("--top", args->top, "Number of peaks to report")->capture_default_str();
  cmd->add_flag("--normalized", args->normalized,
                "Score by zero-mean normalized cross-correlation (Pearson, -1..1)");
  cmd->add_option("--threshold", args->threshold,
                  "Report only scores above this (default: 0.5 with --normalized, else none)");
  cmd->add_flag("--json", args->json, "Print the peaks as one JSON object");
  cmd->add_option("--map", args->map, "Write the correlation map (.nrrd .mha .nii ...)");
  cmd->add_option("--threads", args->threads, "Threads (default: all cores)");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress or summary on stderr");
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
