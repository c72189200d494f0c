// fvr render: the pipeline wired to its flags. A source (the volume, --hu, --background,
// --nan-as, its colour channels), a renderer (Fourier or raysum, one spectrum per channel,
// built once) and a sink (PNG, float image, orbit frames).
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.h"
#include "fvr/colour.h"
#include "fvr/error.h"
#include "fvr/io/sink.h"
#include "fvr/io/source.h"
#include "fvr/io/transfer_function.h"
#include "fvr/io/volume_io.h"
#include "fvr/renderer.h"
#include "fvr/spectrum.h"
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
  std::string colormap, tf;  // colour: a scalar volume through a map or transfer function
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
  check_kernel_choice(a.tolerance, a.kernel);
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

// The renderer's options: method, spectrum settings, projection options.
RenderOptions render_options(const RenderArgs& a) {
  RenderOptions r;
  r.method = a.method == "raysum" ? RenderMethod::raysum : RenderMethod::fourier;
  r.spectrum = spectrum_options(a);
  r.threads = a.threads;
  if (a.level < 0 || a.level > 8) throw UsageError("--level: must be between 0 and 8");
  if ((a.level > 0 || !a.filter.empty()) && a.method == "raysum")
    throw UsageError("--filter and --level need --method fourier");
  r.project.level = a.level;
  if (!(a.energy_threshold >= 0 && a.energy_threshold < 1))
    throw UsageError("--energy-threshold: must be in [0, 1)");
  if (a.energy_threshold > 0 && a.method == "raysum")
    throw UsageError("--energy-threshold needs --method fourier");
  r.project.energy_threshold = a.energy_threshold;
  // highboost's default cut-off (a quarter of the voxels' Nyquist) is the renderer's
  if (!a.filter.empty()) r.project.filter = parse_filter(a.filter);
  return r;
}

// The source's options: the source flags, and the colour flags checked before any reading.
io::SourceOptions source_options(const RenderArgs& a) {
  io::SourceOptions o = source_options(a.source);
  o.colormap = a.colormap;
  if (!a.tf.empty()) {
    try {
      o.transfer_function = io::read_transfer_function(a.tf);
    } catch (const UsageError& e) {
      throw UsageError(std::string("--tf ") + e.what());
    } catch (const Error& e) {
      throw Error(std::string("--tf: ") + e.what());
    }
    o.transfer_function_name = a.tf;
  } else if (!a.colormap.empty()) {
    colormap(a.colormap, 0, 1);  // an unknown name fails before the volume is read
  }
  if ((!a.colormap.empty() || !a.tf.empty()) && !a.source.input.empty() &&
      io::read_volume_info(a.source.input).components == 3)
    throw UsageError(std::string(a.tf.empty() ? "--colormap" : "--tf") +
                     " maps a scalar volume, but '" + a.source.input +
                     "' has 3 components (rendered in colour without it)");
  return o;
}

// "; energy threshold 0.01 skipped 12.3% of the samples, error bound ..." or nothing.
std::string energy_note(double threshold, const RenderReport& report) {
  if (threshold <= 0) return "";
  char note[160];
  std::snprintf(note, sizeof note,
                "; energy threshold %g skipped %.1f%% of the samples, "
                "error bound %.2g of the image maximum",
                threshold, 100 * report.skipped_fraction, report.error_bound);
  return note;
}

void run(const RenderArgs& a) {
  // Validate everything that needs no volume first: the sink's paths, the view, the renderer
  if (a.orbit_given && (a.orbit < 1 || a.orbit > kMaxOrbit))
    throw UsageError("--orbit: must be 1 to " + std::to_string(kMaxOrbit) + " views");
  if (a.bit_depth != 8 && a.bit_depth != 16) throw UsageError("--bit-depth: must be 8 or 16");
  check_threads(a.threads);
  // Nothing the user gave may be overwritten: the volume's files and the option files
  if (!a.source.input.empty()) io::protect_inputs(io::volume_files(a.source.input));
  io::protect_inputs({a.kernel_file, a.tf});
  io::OutputOptions out;
  out.invert = a.invert;
  out.bit_depth = a.bit_depth;
  if (a.window != "auto") out.window = parse_pair(a.window, "--window");
  const io::ImageSink sink(a.output, out, a.orbit);  // a pattern's %d field, every path
  const ViewRequest request = view_request(a);
  RenderOptions options = render_options(a);

  // Source: the channel volumes, and the views
  const io::SourceOptions source_opts = source_options(a);
  Progress progress(a.quiet);
  io::Source source = load_source(source_opts, progress);
  const bool colour = source.channels.size() == 3;
  const View base = resolve_view(request, source.channels[0].geometry());
  const std::vector<View> views = a.orbit > 0 ? orbit_views(base, a.orbit) : std::vector{base};

  // Renderer: one spectrum per channel (each channel volume freed once its spectrum holds it)
  options.spectrum.progress = [&](const std::string& stage, double f) {
    progress.update(stage, f);
  };
  const Renderer renderer(std::move(source.channels), options);
  const double prepared = progress.seconds();

  // Sink: each view as it is done
  RenderReport report;
  renderer.render(
      views,
      [&](std::size_t i, std::vector<Image>&& images) {
        sink.write(i, std::move(images));
        if (views.size() > 1) progress.update("rendering views", (i + 1.0) / views.size());
      },
      &report);

  // The summary
  if (!report.tolerance_met)
    std::fprintf(stderr,
                 "fvr: warning: the memory limit capped the slice period; the fold of the "
                 "projection's tails is estimated at up to %.1e of the image maximum, above the "
                 "tolerance\n",
                 report.fold_estimate);
  const std::string method =
      colour ? (renderer.spectrum() ? renderer.describe() + ", 3 spectra" : "raysum per channel")
             : renderer.describe();
  const std::string what = colour ? source.description + " (" + source.colour + "; " + method + ")"
                                  : source.description + " (" + method + ")";
  const int frames = static_cast<int>(views.size());
  char line[1024];
  std::snprintf(line, sizeof line, "%d %sview%s %dx%d of %s in %.2f s (prepare %.2f s) -> %s%s",
                frames, colour ? "colour " : "", frames > 1 ? "s" : "", base.width, base.height,
                what.c_str(), progress.seconds(), prepared, a.output.c_str(),
                energy_note(renderer.spectrum() ? a.energy_threshold : 0, report).c_str());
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
