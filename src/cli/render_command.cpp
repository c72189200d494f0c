// fvr render: load a volume, build its spectrum once, render one view or an orbit.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "colour_render.h"
#include "commands.h"
#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/raysum.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "fvr/io/image_output.h"
#include "fvr/io/volume_io.h"
#include "parse.h"

namespace fvr::cli {

namespace {

constexpr int kMaxOrbit = 100000;

struct RenderArgs {
  SourceArgs source;
  std::string output = "fvr.png";
  std::string method = "fourier";
  std::string kernel;
  int kernel_width = 0;
  double pad = 0;
  double tolerance = 0;
  std::string precision;
  std::string transform = "fourier";
  std::string kernel_file;
  std::string view_dir, up, center, size;
  double azimuth = 0, elevation = 0, roll = 0, pixel_spacing = 0;
  int orbit = 0;
  bool orbit_given = false;
  std::string filter;
  int level = 0;
  double energy_threshold = 0;
  std::string window = "auto";
  bool invert = false;
  int bit_depth = 8;
  int threads = 0;
  bool quiet = false;
  std::string colormap, tf;  // colour (colour_render.cpp)
};

ViewRequest view_request(const RenderArgs& a) {
  ViewRequest r;
  if (!a.view_dir.empty()) r.direction = parse_vec3(a.view_dir, "--view-dir");
  if (!a.up.empty()) r.up = parse_vec3(a.up, "--up");
  if (!a.center.empty()) r.center = parse_vec3(a.center, "--center");
  if (!a.size.empty()) std::tie(r.width, r.height) = parse_size(a.size, "--size");
  for (auto [value, flag] : {std::pair{a.azimuth, "--azimuth"},
                             {a.elevation, "--elevation"},
                             {a.roll, "--roll"},
                             {a.pixel_spacing, "--pixel-spacing"}})
    if (!std::isfinite(value)) throw UsageError(std::string(flag) + ": not a finite number");
  if (a.pixel_spacing < 0 || (a.pixel_spacing == 0 && std::signbit(a.pixel_spacing)))
    throw UsageError("--pixel-spacing: must be positive");
  r.azimuth = a.azimuth;
  r.elevation = a.elevation;
  r.roll = a.roll;
  r.pixel_spacing = a.pixel_spacing;
  return r;
}

SpectrumOptions spectrum_options(const RenderArgs& a) {
  SpectrumOptions o;
  if (!a.kernel.empty()) o.kernel = parse_kernel_type(a.kernel);
  if (a.kernel_width < 0) throw UsageError("--kernel-width: must be positive");
  o.kernel_width = a.kernel_width;
  if (a.pad != 0 && !(a.pad >= 1)) throw UsageError("--pad: the padding factor must be at least 1");
  o.oversampling = a.pad;
  if (!(a.tolerance >= 0) || !std::isfinite(a.tolerance))
    throw UsageError("--tolerance: must be a positive number");
  if (a.tolerance > 0 && !a.kernel.empty())
    throw UsageError("--tolerance chooses the kernel; give --tolerance or --kernel, not both");
  o.tolerance = a.tolerance;
  if (a.precision == "float") o.precision = Precision::single;
  if (a.precision == "double") o.precision = Precision::double_;
  o.threads = a.threads;
  o.transform = a.transform == "hartley" ? Transform::hartley : Transform::fourier;
  if (!a.kernel_file.empty()) {
    if (!a.kernel.empty() || a.tolerance > 0 || a.kernel_width > 0)
      throw UsageError(
          "--kernel-file gives the kernel; leave out --kernel, --kernel-width, --tolerance");
    auto [kernel, sigma] = read_kernel_file(a.kernel_file);
    o.custom_kernel = kernel;
    if (a.pad == 0) o.oversampling = sigma;
  }
  choose_settings(o);  // reject bad combinations before any work
  return o;
}

void check_output(const std::string& path) {
  io::check_not_an_input(path);
  if (!io::is_supported_image_extension(path))
    throw UsageError("output '" + path +
                     "': unsupported extension (use .png .nrrd .nhdr .mha .mhd .nii .nii.gz .tif)");
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
  if (access(parent.empty() ? "." : parent.c_str(), W_OK) != 0)
    throw Error("cannot write '" + path + "': folder is not writable");
}

void run(const RenderArgs& a) {
  // Validate everything that needs no volume first
  if (a.orbit_given && (a.orbit < 1 || a.orbit > kMaxOrbit))
    throw UsageError("--orbit: must be 1 to " + std::to_string(kMaxOrbit) + " views");
  if (a.bit_depth != 8 && a.bit_depth != 16) throw UsageError("--bit-depth: must be 8 or 16");
  check_threads(a.threads);
  const int frames = std::max(1, a.orbit);
  if (a.orbit > 0) frame_path(a.output, 0);  // throws without a %d field
  // Nothing the user gave may be overwritten: the volume's files and the option files
  if (!a.source.input.empty()) io::protect_inputs(io::volume_files(a.source.input));
  io::protect_inputs({a.kernel_file, a.tf});
  for (int i = 0; i < (a.orbit > 0 ? frames : 1); ++i)
    check_output(a.orbit > 0 ? frame_path(a.output, i) : a.output);
  io::OutputOptions out;
  out.invert = a.invert;
  out.bit_depth = a.bit_depth;
  if (a.window != "auto") out.window = parse_pair(a.window, "--window");
  const ViewRequest request = view_request(a);
  const SpectrumOptions options = spectrum_options(a);
  if (a.level < 0 || a.level > 8) throw UsageError("--level: must be between 0 and 8");
  if ((a.level > 0 || !a.filter.empty()) && a.method == "raysum")
    throw UsageError("--filter and --level need --method fourier");
  ProjectOptions project;
  project.level = a.level;
  if (!(a.energy_threshold >= 0 && a.energy_threshold < 1))
    throw UsageError("--energy-threshold: must be in [0, 1)");
  if (a.energy_threshold > 0 && a.method == "raysum")
    throw UsageError("--energy-threshold needs --method fourier");
  project.energy_threshold = a.energy_threshold;
  if (!a.filter.empty()) project.filter = FrequencyFilter::parse(a.filter, 1.0);  // checked

  // Colour (section 6): --colormap, --tf or a 3-component input, see colour_render.cpp
  if (wants_colour(a.colormap, a.tf, a.source.input))
    return render_colour({.source = a.source,
                          .colormap = a.colormap,
                          .tf_path = a.tf,
                          .view = request,
                          .spectrum = options,
                          .project = project,
                          .filter = a.filter,
                          .raysum = a.method == "raysum",
                          .threads = a.threads,
                          .output = out,
                          .output_path = a.output,
                          .orbit = a.orbit,
                          .quiet = a.quiet});

  // Load the volume and resolve the view
  Progress progress(a.quiet);
  std::string what;
  const Volume vol = load_volume(a.source, progress, &what);
  const VolumeGeometry& geom = vol.geometry();
  const View base = resolve_view(request, geom);
  if (!a.filter.empty())  // highboost's default cut-off: a quarter of the voxels' Nyquist
    project.filter = FrequencyFilter::parse(a.filter, 1 / (8 * geom.min_spacing()));

  // Render and write each frame
  std::unique_ptr<Spectrum> spectrum;
  std::string method = "raysum";
  if (a.method == "fourier") {
    SpectrumOptions o = options;
    o.progress = [&](const std::string& stage, double f) { progress.update(stage, f); };
    spectrum = std::make_unique<Spectrum>(vol, o);
    const Settings& s = spectrum->settings();
    method = spectrum->kernel().name() + ", pad " + std::to_string(s.oversampling).substr(0, 4) +
             ", " + to_string(s.precision) + (s.transform == Transform::hartley ? ", hartley" : "");
  }
  const double prepared = progress.seconds();
  std::vector<View> views;
  for (int i = 0; i < frames; ++i)
    views.push_back(a.orbit > 0 ? orbit(base, 360.0 * i / frames) : base);
  bool tolerance_missed = false;
  double worst_fold = 0;
  const auto write = [&](std::size_t i, Image&& img) {
    check_finite(img);
    io::write_image(img, a.orbit > 0 ? frame_path(a.output, static_cast<int>(i)) : a.output, out);
    if (frames > 1) progress.update("rendering views", (i + 1.0) / frames);
  };
  std::string energy_note;
  if (spectrum) {
    // One view at a time, keeping what each view reports
    double skipped = 0, bound = 0;
    for (std::size_t i = 0; i < views.size(); ++i) {
      ProjectStats stats;
      write(i, spectrum->project(views[i], project, &stats));
      skipped += stats.skipped_fraction / views.size();
      bound = std::max(bound, stats.error_bound);
      tolerance_missed = tolerance_missed || !stats.tolerance_met;
      worst_fold = std::max(worst_fold, stats.fold_estimate);
    }
    if (a.energy_threshold > 0) {
      char note[160];
      std::snprintf(note, sizeof note,
                    "; energy threshold %g skipped %.1f%% of the samples, "
                    "error bound %.2g of the image maximum",
                    a.energy_threshold, 100 * skipped, bound);
      energy_note = note;
    }
  } else {
    for (std::size_t i = 0; i < views.size(); ++i) write(i, raysum(vol, views[i], a.threads));
  }
  if (tolerance_missed)
    std::fprintf(stderr,
                 "fvr: warning: the memory limit capped the slice period; the fold of the "
                 "projection's tails is estimated at up to %.1e of the image maximum, above the "
                 "tolerance\n",
                 worst_fold);
  char line[768];
  std::snprintf(line, sizeof line, "%d view%s %dx%d of %s (%s) in %.2f s (prepare %.2f s) -> %s%s",
                frames, frames > 1 ? "s" : "", base.width, base.height, what.c_str(),
                method.c_str(), progress.seconds(), prepared, a.output.c_str(),
                energy_note.c_str());
  progress.summary(line);
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand("render", "Render X-ray projections of a volume");
  add_source_options(*cmd, args->source);
  cmd->add_option("-o,--output", args->output,
                  "Output image: .png (windowed) or float line integrals .nrrd .nhdr .mha .mhd "
                  ".nii .nii.gz .tif; with --orbit a pattern like out_%03d.png")
      ->capture_default_str();
  cmd->add_option("--method", args->method, "fourier (default) or raysum (spatial reference)")
      ->check(CLI::IsMember({"fourier", "raysum"}));
  cmd->add_option("--kernel", args->kernel,
                  "nearest, trilinear, hamming-sinc, pocs or kaiser-bessel (default)");
  cmd->add_option("--kernel-width", args->kernel_width, "Kernel width in spectrum samples");
  cmd->add_option("--kernel-file", args->kernel_file,
                  "A filter made by fvr filter design (FILTER.json)");
  cmd->add_option("--pad", args->pad, "Zero-padding (oversampling) factor, default 2");
  cmd->add_option("--tolerance", args->tolerance,
                  "Pick kernel, width, padding and precision to meet this relative error");
  cmd->add_option("--precision", args->precision, "float or double")
      ->check(CLI::IsMember({"float", "double"}));
  cmd->add_option("--transform", args->transform,
                  "fourier (default) or hartley (the real Hartley transform, section 5.1)")
      ->check(CLI::IsMember({"fourier", "hartley"}));
  cmd->add_option("--view-dir", args->view_dir, "Direction rays travel, X,Y,Z (default 0,1,0)");
  cmd->add_option("--up", args->up, "Up vector X,Y,Z (default 0,0,1)");
  cmd->add_option("--azimuth", args->azimuth, "Degrees about the up vector");
  cmd->add_option("--elevation", args->elevation, "Degrees the camera rises over the volume");
  cmd->add_option("--roll", args->roll, "Degrees about the view direction");
  cmd->add_option("--size", args->size, "Image size WxH (default: holds the projected volume)");
  cmd->add_option("--pixel-spacing", args->pixel_spacing,
                  "Pixel size in world units (default: the smallest voxel spacing)");
  cmd->add_option("--center", args->center, "Image centre X,Y,Z (default: the volume centre)");
  cmd->add_option("--orbit", args->orbit, "Render N views around the up axis")
      ->each([args](const std::string&) { args->orbit_given = true; });
  cmd->add_option("--filter", args->filter,
                  "Frequency-domain filter: lowpass:F, highpass:F, bandpass:F1,F2, "
                  "highboost:GAIN[,F] (cycles per world unit, Gaussian roll-off)");
  cmd->add_option("--level", args->level,
                  "Progressive refinement level: resample only the central 1/2^L of the band");
  cmd->add_option("--energy-threshold", args->energy_threshold,
                  "Skip the spectrum's lowest-energy bricks holding this fraction of the energy");
  cmd->add_option("--window", args->window, "PNG window: auto (0.5-99.5 percentiles) or LO,HI")
      ->capture_default_str();
  cmd->add_flag("--invert", args->invert, "PNG: dense = white (the radiograph look)");
  cmd->add_option("--bit-depth", args->bit_depth, "PNG bit depth, 8 or 16")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads (default: all cores)");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress or summary on stderr");
  auto* colour_map = cmd->add_option(
      "--colormap", args->colormap,
      "Colour: map the scalar volume through gray, hot, bone, cool or viridis, stretched over "
      "its 0.5-99.5 percentile values, one projection per channel");
  cmd->add_option("--tf", args->tf,
                  "Colour: map the scalar volume through a JSON transfer function "
                  "{\"points\": [[value, r, g, b], ...]}")
      ->excludes(colour_map);
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
