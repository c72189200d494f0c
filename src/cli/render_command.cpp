// fvr render: the pipeline wired to its flags. A source (the volume, --hu, --background,
// --nan-as, its colour channels), a renderer (Fourier or raysum, one spectrum per channel,
// built once) and a sink (PNG, float image, orbit frames, a projection stack and its view list).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "commands.h"
#include "frame_writer.h"
#include "fvr/colour.h"
#include "fvr/ctf.h"
#include "fvr/error.h"
#include "fvr/io/sink.h"
#include "fvr/io/source.h"
#include "fvr/io/stack.h"
#include "fvr/io/star.h"
#include "fvr/io/transfer_function.h"
#include "fvr/io/view_list.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/relion_geometry.h"
#include "fvr/renderer.h"
#include "fvr/spectrum.h"
#include "fvr/view_sets.h"
#include "parse.h"
#include "render_session.h"
#include "spectrum_flags.h"
#ifdef FVR_HAVE_MPI
#include "fvr/mpi/distributed.h"
#include "mpi_session.h"
#endif

namespace fvr::cli {

namespace {

constexpr int kMaxOrbit = 100000;
// Rendered frames waiting for the writer at most, and the memory they may hold together
constexpr std::size_t kFramesInFlight = 4;
constexpr double kFrameQueueBytes = 256.0 * (1 << 20);

struct RenderArgs {
  SourceArgs source;
  std::string output = "fvr.png";
  std::string method = "fourier";
  SpectrumArgs spectrum;
  std::string plan = "estimate";
  std::string reduction = "auto";
  std::string transform = "fourier";
  std::string view_dir, up, center, size;
  double azimuth = 0, elevation = 0, roll = 0, pixel_spacing = 0;
  int orbit = 0;
  bool orbit_given = false;
  std::string filter;
  int level = 0;
  double energy_threshold = 0;
  std::string depth_cue, shade;
  // The CTF: --ctf applies a STAR file's (or, with --defocus, the flags')
  bool ctf = false;
  std::string defocus;
  double voltage = 300, cs = 2.7, amplitude_contrast = 0.1, phase_shift = 0, bfactor = 0;
  bool phase_flip = false;  // |CTF|: the images a phase-flipped data set holds
  std::string window = "auto";
  std::string png_compression;  // empty: fast for frame sequences, small for one image
  bool invert = false;
  int bit_depth = 8;
  int threads = 0;
  std::string memory_limit;
  bool quiet = false;
  std::string colormap, tf;  // colour: a scalar volume through a map or transfer function
  // Stacks and view lists
  bool output_given = false, reduction_given = false;
  std::string stack, geometry, tilt_axis;
  double arc = 360;
  int random_views = 0;
  std::uint64_t seed = 1;
  std::vector<std::string> view_flags;  // the view flags given, by name
};

// The flags that choose views; with an existing --geometry file none may be given.
constexpr const char* kViewFlags[] = {
    "--view-dir",      "--up",     "--azimuth", "--elevation", "--roll", "--size",
    "--pixel-spacing", "--center", "--orbit",   "--tilt-axis", "--arc",  "--random-views",
    "--seed"};

bool given(const RenderArgs& a, const std::string& flag) {
  return std::find(a.view_flags.begin(), a.view_flags.end(), flag) != a.view_flags.end();
}

// Where the views come from: flags (an orbit, a tilt axis, random directions, one view) or an
// existing geometry file. Checks the combinations and reads the file (protecting it).
struct ViewSource {
  std::optional<io::ViewList> list;           // read from --geometry FILE.json
  std::optional<io::ParticleList> particles;  // read from --geometry FILE.star
  int count = 1;                              // views to render
};

ViewSource view_source(const RenderArgs& a) {
  ViewSource src;
  const bool exists = !a.geometry.empty() && std::filesystem::exists(a.geometry);
  if (exists && !a.view_flags.empty())
    throw UsageError("--geometry '" + a.geometry + "' exists and gives the views; leave out " +
                     a.view_flags.front() + " (or name a new file to write the views to)");
  if (exists) {
    io::protect_inputs({a.geometry});
    if (io::is_star_file(a.geometry)) {
      src.particles = io::read_particles(a.geometry);
      src.count = static_cast<int>(src.particles->particles.size());
    } else {
      src.list = io::read_view_list(a.geometry);
      src.count = static_cast<int>(src.list->views.size());
    }
    return src;
  }
  if (a.random_views != 0 || given(a, "--random-views")) {
    if (a.random_views < 1 || a.random_views > kMaxOrbit)
      throw UsageError("--random-views: must be 1 to " + std::to_string(kMaxOrbit) + " views");
    for (const char* flag : {"--orbit", "--tilt-axis", "--arc", "--view-dir", "--up", "--azimuth",
                             "--elevation", "--roll"})
      if (given(a, flag))
        throw UsageError(std::string("--random-views chooses the directions; leave out ") + flag);
    src.count = a.random_views;
  } else if (given(a, "--seed")) {
    throw UsageError("--seed needs --random-views");
  }
  if (given(a, "--arc") && !a.orbit_given) throw UsageError("--arc needs --orbit N");
  if (!std::isfinite(a.arc) || a.arc == 0 || std::abs(a.arc) > 3600)
    throw UsageError("--arc: degrees, not 0, at most 3600 in size");
  if (!a.tilt_axis.empty()) {
    for (const char* flag : {"--up", "--elevation", "--roll"})
      if (given(a, flag))
        throw UsageError(std::string("--tilt-axis sets the up vector; leave out ") + flag);
    tilt_request({}, parse_vec3(a.tilt_axis, "--tilt-axis"));  // a bad axis before any work
  }
  if (a.orbit_given) src.count = a.orbit;
  return src;
}

// The particles' views of the map: each optics group's box and pixel size (the 3.0 form
// without them: the map's x size and spacing).
std::vector<View> particle_views(const io::ParticleList& list, const VolumeGeometry& map) {
  std::vector<View> views;
  views.reserve(list.particles.size());
  for (const io::Particle& p : list.particles) {
    const io::OpticsGroup& g = list.optics_of(p);
    const int size = g.image_size > 0 ? g.image_size : static_cast<int>(map.size[0]);
    views.push_back(
        relion_view(map, p.pose, size, size, g.pixel_size > 0 ? g.pixel_size : map.spacing.x));
  }
  return views;
}

// The particles of rendered views as a STAR file names them: image i + 1 of `stack`, with the
// input particles' optics groups and CTFs where the views came from a STAR file, else one
// optics group of the views' box and pixel size.
io::ParticleList rendered_particles(const std::vector<View>& views, const VolumeGeometry& map,
                                    const std::optional<io::ParticleList>& input,
                                    const std::string& stack, bool phase_flipped) {
  io::ParticleList out;
  if (input) {
    out.optics = input->optics;
  } else {
    io::OpticsGroup g;
    g.pixel_size = views.front().pixel_spacing;
    g.image_size = views.front().width;
    out.optics = {g};
  }
  for (std::size_t i = 0; i < views.size(); ++i) {
    io::Particle p = input ? input->particles[i] : io::Particle{};
    p.stack = stack;
    p.index = static_cast<int>(i + 1);
    p.pose = relion_pose(map, views[i]);
    out.particles.push_back(p);
  }
  for (io::OpticsGroup& g : out.optics) {
    g.image_size = views.front().width;
    g.phase_flipped = g.phase_flipped || phase_flipped;
  }
  return out;
}

// The views of the flags or the file, against the volume's grid.
std::vector<View> resolve(const RenderArgs& a, const ViewSource& src, const ViewRequest& request,
                          const VolumeGeometry& grid) {
  if (src.list) return io::resolve_views(*src.list, grid);
  if (src.particles) return particle_views(*src.particles, grid);
  if (a.random_views > 0) return random_views(a.random_views, a.seed, request, grid);
  const ViewRequest r =
      a.tilt_axis.empty() ? request : tilt_request(request, parse_vec3(a.tilt_axis, "--tilt-axis"));
  return a.orbit > 0 ? fitted_arc_views(r, grid, a.orbit, a.arc)
                     : std::vector{resolve_view(r, grid)};
}

// Refuses a view list output the user gave as an input, or one in a missing folder.
void check_geometry_output(const std::string& path) {
  io::check_not_an_input(path);
  if (extension(path) != ".json" && !io::is_star_file(path))
    throw UsageError("--geometry '" + path + "': a view list is a .json or a RELION .star file");
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
}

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
  SpectrumOptions o = spectrum_options(a.spectrum, a.threads);
  o.transform = a.transform == "hartley" ? Transform::hartley : Transform::fourier;
  choose_settings(o);  // reject bad combinations before any work
  return o;
}

// "--memory-limit 12G": bytes, with an optional binary suffix K, M, G or T.
std::size_t parse_memory_limit(const std::string& text) {
  if (text.empty()) return 0;
  std::string digits = text;
  double scale = 1;
  const std::string suffixes = "KMGT";
  if (const auto k = suffixes.find(static_cast<char>(std::toupper(text.back())));
      k != std::string::npos) {
    scale = std::pow(1024.0, static_cast<double>(k + 1));
    digits.pop_back();
  }
  const double bytes = parse_number(digits, "--memory-limit") * scale;
  if (!(bytes >= 1) || bytes > 1e18)
    throw UsageError("--memory-limit: bytes (K, M, G, T for KiB .. TiB), at least 1");
  return static_cast<std::size_t>(bytes);
}

// --defocus U[,V[,ANGLE]] (Å, degrees) and the microscope's flags as one CTF for every view.
Ctf ctf_flags(const RenderArgs& a) {
  Ctf c;
  c.enabled = true;
  const std::vector<double> d = parse_numbers(a.defocus, "--defocus");
  if (d.empty() || d.size() > 3) throw UsageError("--defocus: U[,V[,ANGLE]] in Å and degrees");
  c.defocus_u = d[0];
  c.defocus_v = d.size() > 1 ? d[1] : d[0];
  c.defocus_angle = d.size() > 2 ? d[2] : 0;
  c.voltage = a.voltage;
  c.spherical_aberration = a.cs;
  c.amplitude_contrast = a.amplitude_contrast;
  c.phase_shift = a.phase_shift;
  c.bfactor = a.bfactor;
  c.phase_flipped = a.phase_flip;
  try {
    c.check();
  } catch (const UsageError& e) {
    throw UsageError(std::string("--defocus, --voltage, --cs, --amplitude-contrast: ") + e.what());
  }
  return c;
}

// The renderer's options: method, spectrum settings, projection options.
RenderOptions render_options(const RenderArgs& a) {
  RenderOptions r;
  r.method = a.method == "raysum" ? RenderMethod::raysum : RenderMethod::fourier;
  r.spectrum = spectrum_options(a);
  r.spectrum.memory_limit = parse_memory_limit(a.memory_limit);
  r.spectrum.measure_plans = a.plan == "measure";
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
  r.project.lighting = parse_lighting(a.depth_cue, a.shade);
  if (r.project.lighting.active() && a.method == "raysum")
    throw UsageError("--depth-cue and --shade need --method fourier");
  if (r.project.lighting.active() && a.energy_threshold > 0)
    throw UsageError("--depth-cue and --shade do not combine with --energy-threshold");
  if (r.project.lighting.active() && r.spectrum.transform == Transform::hartley)
    throw UsageError("--depth-cue and --shade need --transform fourier");
  if (!a.defocus.empty()) r.project.ctf = ctf_flags(a);
  if (r.project.ctf.enabled && a.method == "raysum")
    throw UsageError("--defocus needs --method fourier");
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

// The buffer a --stack fills until it is written (io::StackBuffer), against the memory
// available, before any view is rendered.
void check_stack_memory(const std::vector<View>& views) {
  const View& base = views.front();
  const double bytes = 1.0 * sizeof(float) * base.width * base.height * views.size();
  if (bytes > static_cast<double>(available_memory()))
    throw Error("--stack: " + std::to_string(views.size()) + " views of " +
                std::to_string(base.width) + "x" + std::to_string(base.height) + " need " +
                format_bytes(bytes) + ", only " +
                format_bytes(static_cast<double>(available_memory())) + " available");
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

// The STAR file of a stack rendered from particles: the stack's name with .star.
std::string star_beside(const std::string& stack) {
  return std::filesystem::path(stack).replace_extension(".star").string();
}

// Where a render's images go: each view's files as it is done (several views written on a
// thread of their own while the next ones render: a frame's file takes longer to write than
// its view to render), the --stack filled as the views arrive and written at the end, the
// --geometry view list.
class Outputs {
 public:
  Outputs(const RenderArgs& a, std::optional<io::ImageSink>& sink, bool write_images,
          bool write_geometry, const std::optional<io::ParticleList>& particles, Progress& progress)
      : a_(a),
        sink_(sink),
        write_images_(write_images),
        write_geometry_(write_geometry),
        particles_(particles),
        progress_(progress) {}

  void take(std::size_t i, std::vector<Image>&& images, std::size_t count) {
    if (!writer_ && sink_ && count > 1) {
      const double frame = 4.0 * images.size() * images[0].width * images[0].height;
      writer_.emplace(*sink_,
                      static_cast<std::size_t>(std::clamp(kFrameQueueBytes / frame, 1.0,
                                                          static_cast<double>(kFramesInFlight))));
    }
    if (!a_.stack.empty()) {
      io::check_finite(images[0]);
      if (!stack_)
        stack_.emplace(images[0].width, images[0].height, images[0].pixel_spacing, count);
      stack_->set(i, images[0]);
    }
    if (writer_)
      writer_->push(i, std::move(images));
    else if (sink_)
      sink_->write(i, std::move(images));
    if (count > 1) progress_.update("rendering views", (i + 1.0) / count);
  }

  // The frames, the stack and the view list; a STAR file of the stack's particles beside a
  // stack rendered from one (STACK.star) or where --geometry names a new one.
  void finish(const std::vector<View>& views, const VolumeGeometry& map) {
    if (writer_) writer_->finish();
    if (stack_) stack_->write(a_.stack);
    if (write_geometry_ && !io::is_star_file(a_.geometry))
      io::write_view_list(views, a_.geometry);
    else if (write_geometry_)
      io::write_particles(rendered_particles(views, map, particles_, a_.stack, a_.phase_flip),
                          a_.geometry);
    if (particles_ && stack_)
      io::write_particles(rendered_particles(views, map, particles_, a_.stack, a_.phase_flip),
                          star_of_stack());
  }

  std::string star_of_stack() const { return star_beside(a_.stack); }

  // "out_%03d.png, stack s.nrrd, views v.json" for the summary line
  std::string targets() const {
    std::string t = write_images_ ? a_.output : "";
    if (!a_.stack.empty()) t += (t.empty() ? "stack " : ", stack ") + a_.stack;
    if (write_geometry_) t += ", views " + a_.geometry;
    if (particles_ && stack_) t += ", particles " + star_of_stack();
    return t;
  }

 private:
  const RenderArgs& a_;
  std::optional<io::ImageSink>& sink_;
  bool write_images_, write_geometry_;
  const std::optional<io::ParticleList>& particles_;
  Progress& progress_;
  std::optional<io::StackBuffer> stack_;
  std::optional<FrameWriter> writer_;
};

void warn_unless_tolerance_met(const RenderReport& report) {
  if (!report.tolerance_met)
    std::fprintf(stderr,
                 "fvr: warning: the lattice quadrature bounds no error: the tolerance holds on "
                 "band-limited volumes alone (--quadrature gauss bounds it on any)\n");
}

// What a render writes, checked before anything is read: the views' source, the image sink (a
// frame pattern for several views), the stack and the view list's paths.
struct OutputPlan {
  ViewSource views;
  std::optional<io::ImageSink> sink;
  bool write_images = false, write_geometry = false;
};

void plan_outputs(const RenderArgs& a, OutputPlan& plan) {
  if (a.orbit_given && (a.orbit < 1 || a.orbit > kMaxOrbit))
    throw UsageError("--orbit: must be 1 to " + std::to_string(kMaxOrbit) + " views");
  if (a.bit_depth != 8 && a.bit_depth != 16) throw UsageError("--bit-depth: must be 8 or 16");
  // Nothing the user gave may be overwritten: the volume's files and the option files
  if (!a.source.input.empty()) io::protect_inputs(io::volume_files(a.source.input));
  io::protect_inputs({a.spectrum.kernel_file, a.tf});
  plan.views = view_source(a);
  io::OutputOptions out;
  out.invert = a.invert;
  out.bit_depth = a.bit_depth;
  if (a.window == "per-frame")
    out.window_per_frame = true;
  else if (a.window != "auto")
    out.window = parse_pair(a.window, "--window");
  // Images are written unless only a stack is asked for; several views need a frame pattern.
  plan.write_images = a.output_given || a.stack.empty();
  const int frames = a.orbit_given ? a.orbit : plan.views.count > 1 ? plan.views.count : 0;
  if (!a.png_compression.empty() && a.png_compression != "fast" && a.png_compression != "small")
    throw UsageError("--png-compression: fast or small, not '" + a.png_compression + "'");
  const bool fast = a.png_compression.empty() ? frames > 0 : a.png_compression == "fast";
  out.png_compression = fast ? io::PngCompression::fast : io::PngCompression::small;
  if (plan.write_images) plan.sink.emplace(a.output, out, frames);  // a pattern's %d field
  if (!a.stack.empty()) io::check_stack_output(a.stack);
  plan.write_geometry = !a.geometry.empty() && !plan.views.list && !plan.views.particles;
  if (plan.write_geometry) check_geometry_output(a.geometry);
  if (!a.stack.empty() && (a.stack == a.geometry || (plan.write_images && a.stack == a.output)))
    throw UsageError("--stack names the same file as " +
                     std::string(a.stack == a.geometry ? "--geometry" : "-o"));
  if (plan.write_geometry && io::is_star_file(a.geometry) && a.stack.empty())
    throw UsageError("--geometry '" + a.geometry +
                     "': a STAR file names its particles' images; give --stack FILE.mrcs");
  if (plan.views.particles && !a.stack.empty()) {
    const std::string star = star_beside(a.stack);
    io::check_not_an_input(star);  // the particles' STAR file beside the stack
    if (star == a.output) throw UsageError("--stack's STAR file '" + star + "' is also -o");
  }
}

// Under mpiexec, and whether this process writes (rank 0).
std::pair<bool, bool> launch() {
#ifdef FVR_HAVE_MPI
  if (mpi_launched()) return {true, mpi_rank() == 0};
#endif
  return {false, true};
}

// The one-process session, or the ranks' under mpiexec.
std::unique_ptr<RenderSession> open_session(const RenderArgs& a, const io::SourceOptions& source,
                                            const RenderOptions& options, Progress& progress) {
#ifdef FVR_HAVE_MPI
  if (launch().first) return distributed_session(source, options, a.reduction, progress);
#else
  (void)a;
#endif
  return local_session(source, options, progress);
}

void run(const RenderArgs& a) {
  // Everything that needs no volume first: the outputs, the view, the options, the source's
  check_threads(a.threads);
  OutputPlan plan;
  plan_outputs(a, plan);
  const ViewRequest request = view_request(a);
  const RenderOptions options = render_options(a);
  const io::SourceOptions source_opts = source_options(a);
  if (!a.stack.empty() && io::has_colour(source_opts))
    throw UsageError("--stack holds scalar projections; a colour render has three channels");
  if (a.ctf && !a.defocus.empty())
    throw UsageError("--ctf takes the STAR file's CTFs; --defocus gives one itself: not both");
  if (a.ctf && !plan.views.particles)
    throw UsageError("--ctf applies the CTFs of --geometry FILE.star (or give --defocus)");
  if (a.phase_flip && !a.ctf && a.defocus.empty())
    throw UsageError("--phase-flip takes the sign off a CTF: give --ctf or --defocus");
  const auto [distributed, root] = launch();
  if (a.reduction_given && !distributed)
    throw UsageError("--reduction sums the ranks' slices under mpiexec; this is one process");

  // The session, then the views against its grid
  Progress progress(a.quiet || !root);
  const std::unique_ptr<RenderSession> session = open_session(a, source_opts, options, progress);
  std::vector<View> views;
  session->together([&] {
    views = resolve(a, plan.views, request, session->grid());
    if (session->writes() && !a.stack.empty()) check_stack_memory(views);
  });
  RenderReport report;
  Outputs outputs(a, plan.sink, plan.write_images, plan.write_geometry, plan.views.particles,
                  progress);
  std::vector<Ctf> ctfs = a.ctf && plan.views.particles
                              ? io::particle_ctfs(*plan.views.particles, a.geometry)
                              : std::vector<Ctf>{};
  if (a.phase_flip)
    for (Ctf& c : ctfs) c.phase_flipped = true;
  session->render(
      views,
      [&](std::size_t i, std::vector<Image>&& images) {
        outputs.take(i, std::move(images), views.size());
      },
      report, ctfs);
  session->together([&] {
    if (session->writes()) outputs.finish(views, session->grid());
  });
  if (!session->writes()) return;

  // The summary
  warn_unless_tolerance_met(report);
  const View& base = views.front();
  const int rendered = static_cast<int>(views.size());
  const double threshold = options.method == RenderMethod::fourier ? a.energy_threshold : 0;
  char line[1024];
  std::snprintf(line, sizeof line, "%d %sview%s %dx%d of %s in %.2f s (prepare %.2f s) -> %s%s",
                rendered, session->colour() ? "colour " : "", rendered > 1 ? "s" : "", base.width,
                base.height, session->what(views).c_str(), progress.seconds(),
                session->prepared_s(), outputs.targets().c_str(),
                energy_note(threshold, report).c_str());
  progress.summary(line);
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand("render", "Render X-ray projections of a volume");
  add_source_options(*cmd, args->source);
  cmd->add_option("-o,--output", args->output,
                  "Output image: .png (windowed) or float line integrals .nrrd .nhdr .mha .mhd "
                  ".nii .nii.gz .tif; with several views a pattern like out_%03d.png (optional "
                  "with --stack)")
      ->capture_default_str()
      ->each([args](const std::string&) { args->output_given = true; });
  cmd->add_option("--method", args->method, "fourier (default) or raysum (spatial reference)")
      ->check(CLI::IsMember({"fourier", "raysum"}));
  add_spectrum_flags(*cmd, args->spectrum);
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
  cmd->add_option("--orbit", args->orbit, "Render N views around the up axis (or --tilt-axis)")
      ->each([args](const std::string&) { args->orbit_given = true; });
  cmd->add_option("--arc", args->arc,
                  "Degrees the --orbit views span, N steps of ARC/N from the first (default 360)");
  cmd->add_option("--tilt-axis", args->tilt_axis,
                  "Orbit about this axis X,Y,Z: up = the axis, views perpendicular to it, the "
                  "first along --view-dir made perpendicular");
  cmd->add_option("--random-views", args->random_views,
                  "Render N views of directions uniform on the sphere, random up vectors");
  cmd->add_option("--seed", args->seed, "Seed of --random-views (default 1)");
  cmd->add_option("--stack", args->stack,
                  "Write every view as one float stack W x H x V: .nrrd .nhdr .mha .mhd .nii "
                  ".nii.gz .mrc .mrcs .map .rec .tif .tiff");
  cmd->add_option("--geometry", args->geometry,
                  "View list JSON: an existing file gives the views (no view flags then); "
                  "otherwise the views rendered are written to it");
  cmd->add_option("--filter", args->filter,
                  "Frequency-domain filter: lowpass:F, highpass:F, bandpass:F1,F2, "
                  "highboost:GAIN[,F] (cycles per world unit, Gaussian roll-off)");
  cmd->add_option("--level", args->level,
                  "Progressive refinement level: resample only the central 1/2^L of the band");
  cmd->add_option("--energy-threshold", args->energy_threshold,
                  "Skip the spectrum's lowest-energy bricks holding this fraction of the energy");
  cmd->add_flag("--ctf", args->ctf,
                "Apply each particle's CTF from --geometry FILE.star (docs/cryo-em.md)");
  cmd->add_option("--defocus", args->defocus,
                  "One CTF for every view: defocus U[,V[,ANGLE]] (Å, underfocus positive; "
                  "degrees from the image's x axis)");
  cmd->add_option("--voltage", args->voltage, "The CTF's voltage, kV")->capture_default_str();
  cmd->add_option("--cs", args->cs, "The CTF's spherical aberration, mm")->capture_default_str();
  cmd->add_option("--amplitude-contrast", args->amplitude_contrast, "The CTF's amplitude contrast")
      ->capture_default_str();
  cmd->add_option("--phase-shift", args->phase_shift, "The CTF's phase shift, degrees");
  cmd->add_option("--bfactor", args->bfactor, "The CTF's B-factor, Å²");
  cmd->add_flag("--phase-flip", args->phase_flip,
                "With --ctf or --defocus: |CTF|, the images of phase-flipped data (the STAR file "
                "written beside --stack says so)");
  cmd->add_option("--depth-cue", args->depth_cue,
                  "Depth cueing K in [0, 1]: each point weighted by 1 - K t / D (t its depth "
                  "behind the image centre's plane, D half the volume's diagonal)");
  cmd->add_option("--shade", args->shade,
                  "Directional shading LX,LY,LZ[,AMBIENT]: A f - (1 - A) h l.grad f, l towards "
                  "the light, A = 0.1 unless given (linear, frequency-domain)");
  cmd->add_option("--window", args->window,
                  "PNG window: auto (0.5-99.5 percentiles; a frame sequence takes its first "
                  "frame's for every frame), per-frame (each frame's own) or LO,HI")
      ->capture_default_str();
  cmd->add_option("--png-compression", args->png_compression,
                  "PNG: fast (unfiltered, low zlib level; the default for frame sequences) or "
                  "small (zlib's default with adaptive filters; the default for one image)");
  cmd->add_flag("--invert", args->invert, "PNG: dense = white (the radiograph look)");
  cmd->add_option("--bit-depth", args->bit_depth, "PNG bit depth, 8 or 16")->capture_default_str();
  cmd->add_option("--threads", args->threads,
                  "Threads (default: all cores; under mpiexec the cores shared by a node's ranks)");
  cmd->add_option("--memory-limit", args->memory_limit,
                  "Memory the spectrum and each view may take, per process: bytes or 512M, 12G "
                  "(default: the memory available)");
  cmd->add_option("--plan", args->plan,
                  "estimate (default) or measure: FFTW plans the 3-D transform by measuring "
                  "where its cache has no plan for the size (seconds to minutes, once), then "
                  "keeps it for later runs (docs/performance.md)")
      ->check(CLI::IsMember({"estimate", "measure"}));
  cmd->add_option("--reduction", args->reduction,
                  "Under mpiexec, how each view's half slice is summed onto rank 0: auto "
                  "(default: pipelined when the ranks span more than one node, else blocking), "
                  "blocking (each view's reduction ends first) or pipelined (under way while the "
                  "next view is resampled)")
      ->check(CLI::IsMember({"auto", "blocking", "pipelined"}))
      ->each([args](const std::string&) { args->reduction_given = true; });
  cmd->add_flag("-q,--quiet", args->quiet, "No progress or summary on stderr");
  auto* colour_map = cmd->add_option(
      "--colormap", args->colormap,
      "Colour: map the scalar volume through gray, hot, bone, cool or viridis, stretched over "
      "its 0.5-99.5 percentile values, one projection per channel");
  cmd->add_option("--tf", args->tf,
                  "Colour: map the scalar volume through a JSON transfer function "
                  "{\"points\": [[value, r, g, b], ...]}")
      ->excludes(colour_map);
  cmd->callback([args, cmd] {
    for (const char* flag : kViewFlags)
      if (cmd->count(flag) > 0) args->view_flags.push_back(flag);
    run(*args);
  });
}

}  // namespace fvr::cli
