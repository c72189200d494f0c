// fvr render in colour: three channel volumes, three spectra, one colour image per view.
#include "colour_render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "fvr/colour.h"
#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/raysum.h"
#include "fvr/io/volume_io.h"
#include "parse.h"

namespace fvr::cli {

namespace {

constexpr const char* kChannel[3] = {"red", "green", "blue"};

// The 0.5 and 99.5 percentiles of the finite voxel values (interpolated between order
// statistics, like the PNG auto window); a flat volume still gets a non-empty range.
std::pair<double, double> value_percentiles(const Volume& v) {
  std::vector<float> x;
  x.reserve(v.data.size());
  for (float value : v.data)
    if (std::isfinite(value)) x.push_back(value);
  if (x.empty()) return {0.0, 1.0};
  const auto percentile = [&](double p) {
    const double pos = p * static_cast<double>(x.size() - 1);
    const auto k = static_cast<std::size_t>(std::floor(pos));
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(k), x.end());
    const double a = x[k];
    if (k + 1 >= x.size()) return a;
    const double b = *std::min_element(x.begin() + static_cast<std::ptrdiff_t>(k + 1), x.end());
    return a + (pos - static_cast<double>(k)) * (b - a);
  };
  const double lo = percentile(0.005);
  double hi = percentile(0.995);
  if (!(hi > lo)) hi = lo + std::max(std::abs(lo), 1.0);
  return {lo, hi};
}

// The --tf file's transfer function: a missing file is a runtime error (exit 1), malformed
// contents a usage error (exit 2), both naming the file.
TransferFunction read_transfer_function(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("--tf: cannot read '" + path + "': no such file or not readable");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_transfer_function(text.str());
  } catch (const UsageError& e) {
    throw UsageError("--tf '" + path + "': " + e.what());
  }
}

// What load_volume does after reading, for each channel of a 3-component file.
void prepare_channel(Volume& v, const SourceArgs& a, const char* name) {
  if (a.nan_as && !std::isfinite(*a.nan_as)) throw UsageError("--nan-as: value must be finite");
  if (const auto bad = count_nonfinite(v); bad > 0) {
    if (!a.nan_as)
      throw Error("the " + std::string(name) + " channel has " + std::to_string(bad) +
                  " NaN or infinite voxels; pass --nan-as VALUE to replace them");
    replace_nonfinite(v, static_cast<float>(*a.nan_as));
  }
  if (a.hu) hounsfield_to_attenuation(v, a.mu_water);
  if (!a.background.empty()) {
    const double b =
        a.background == "auto" ? border_median(v) : parse_number(a.background, "--background");
    subtract(v, b);
  }
}

// The three channel volumes and how they were made (for the summary line).
std::vector<Volume> load_channels(const ColourRequest& r, Progress& progress, std::string* what,
                                  std::string* how) {
  const bool mapped = !r.colormap.empty() || !r.tf_path.empty();
  // Step 1: a 3-component file is its own three channels.
  if (!mapped) {
    progress.update("reading", 0);
    io::protect_inputs(io::volume_files(r.source.input));
    std::vector<Volume> channels = io::read_volume_channels(r.source.input, available_memory());
    if (channels.size() != 3) throw Error("'" + r.source.input + "' is not a 3-component volume");
    for (int c = 0; c < 3; ++c) prepare_channel(channels[c], r.source, kChannel[c]);
    const auto& n = channels[0].size;
    *what = r.source.input + " (" + std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" +
            std::to_string(n[2]) + ", 3 components)";
    *how = "colour: the file's 3 components";
    return channels;
  }
  // Step 2: a scalar volume through the transfer function.
  TransferFunction tf;
  if (!r.tf_path.empty()) {
    tf = read_transfer_function(r.tf_path);
  } else {
    colormap(r.colormap, 0, 1);  // an unknown name fails before the volume is read
  }
  if (!r.source.input.empty() && io::read_volume_info(r.source.input).components == 3)
    throw UsageError(std::string(r.tf_path.empty() ? "--colormap" : "--tf") +
                     " maps a scalar volume, but '" + r.source.input +
                     "' has 3 components (rendered in colour without it)");
  Volume vol = load_volume(r.source, progress, what);
  char range[160];
  if (r.tf_path.empty()) {
    const auto [lo, hi] = value_percentiles(vol);
    tf = colormap(r.colormap, lo, hi);
    std::snprintf(range, sizeof range, "colour map %s over %g..%g", r.colormap.c_str(), lo, hi);
  } else {
    std::snprintf(range, sizeof range, "transfer function %s", r.tf_path.c_str());
  }
  *how = range;
  progress.update("transfer function", 0);
  std::array<Volume, 3> rgb = apply_transfer_function(vol, tf);
  return {std::move(rgb[0]), std::move(rgb[1]), std::move(rgb[2])};
}

}  // namespace

bool wants_colour(const std::string& colormap, const std::string& tf_path,
                  const std::string& input) {
  if (!colormap.empty() || !tf_path.empty()) return true;
  if (input.empty()) return false;
  try {
    return io::read_volume_info(input).components == 3;
  } catch (const Error&) {
    return false;  // the scalar path reports it
  }
}

void render_colour(const ColourRequest& r) {
  // Step 1: the channel volumes and the view.
  Progress progress(r.quiet);
  std::string what, how;
  std::vector<Volume> channels = load_channels(r, progress, &what, &how);
  const Volume& first = channels[0];
  const VolumeGeometry& geom = first.geometry();
  const View base = resolve_view(r.view, geom);
  ProjectOptions project = r.project;
  if (!r.filter.empty())  // highboost's default cut-off, as for scalar volumes
    project.filter = FrequencyFilter::parse(r.filter, 1 / (8 * geom.min_spacing()));

  // Step 2: one spectrum per channel, same options; each channel volume is freed once its
  // spectrum holds it.
  std::vector<std::unique_ptr<Spectrum>> spectra;
  std::string method = "raysum per channel";
  if (!r.raysum) {
    const Settings settings = choose_settings(r.spectrum);
    require_memory(3 * Spectrum::estimate_bytes(first.size, settings), r.spectrum.memory_limit,
                   "the three colour spectra");
    for (int c = 0; c < 3; ++c) {
      SpectrumOptions o = r.spectrum;
      o.progress = [&, c](const std::string& stage, double f) {
        progress.update(std::string(kChannel[c]) + ": " + stage, f);
      };
      spectra.push_back(std::make_unique<Spectrum>(channels[c], o));
      channels[c] = Volume();
    }
    const Settings& s = spectra[0]->settings();
    method = spectra[0]->kernel().name() + ", pad " + std::to_string(s.oversampling).substr(0, 4) +
             ", " + to_string(s.precision) +
             (s.transform == Transform::hartley ? ", hartley" : "") + ", 3 spectra";
  }
  const double prepared = progress.seconds();

  // Step 3: each view, three channels, one colour image.
  const int frames = std::max(1, r.orbit);
  double skipped = 0, bound = 0;
  for (int i = 0; i < frames; ++i) {
    const View view = r.orbit > 0 ? orbit(base, 360.0 * i / frames) : base;
    std::array<Image, 3> rgb;
    for (int c = 0; c < 3; ++c) {
      ProjectStats stats;
      rgb[c] = spectra.empty() ? raysum(channels[c], view, r.threads)
                               : spectra[c]->project(view, project, &stats);
      skipped += stats.skipped_fraction / (3.0 * frames);
      bound = std::max(bound, stats.error_bound);
    }
    io::write_colour_image(rgb, r.orbit > 0 ? frame_path(r.output_path, i) : r.output_path,
                           r.output);
    if (frames > 1) progress.update("rendering views", (i + 1.0) / frames);
  }

  // Step 4: the summary line.
  char energy[160] = "";
  if (!spectra.empty() && project.energy_threshold > 0)
    std::snprintf(energy, sizeof energy,
                  "; energy threshold %g skipped %.1f%% of the samples, "
                  "error bound %.2g of the image maximum",
                  project.energy_threshold, 100 * skipped, bound);
  char line[1024];
  std::snprintf(line, sizeof line,
                "%d colour view%s %dx%d of %s (%s; %s) in %.2f s (prepare %.2f s) -> %s%s", frames,
                frames > 1 ? "s" : "", base.width, base.height, what.c_str(), how.c_str(),
                method.c_str(), progress.seconds(), prepared, r.output_path.c_str(), energy);
  progress.summary(line);
}

}  // namespace fvr::cli
