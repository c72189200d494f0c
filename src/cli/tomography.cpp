#include "tomography.h"
#include "spectrum_flags.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/io/stack.h"
#include "fvr/io/star.h"
#include "fvr/io/view_list.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/relion_geometry.h"
#include "parse.h"

namespace fvr::cli {

namespace {

constexpr std::int64_t kMaxSide = 100000;

// --grid NX,NY,NZ --spacing S[,S,S] [--origin X,Y,Z], or --like VOLUME.
VolumeGeometry grid_from_flags(const TomographyArgs& a) {
  VolumeGeometry g;
  if (!a.like.empty()) {
    const io::VolumeInfo info = io::read_volume_info(a.like);
    g.size = info.size;
    g.spacing = info.spacing;
    g.origin = info.origin;
    g.direction = info.direction;
    return g;
  }
  const Vec3 n = parse_vec3(a.grid, "--grid");
  for (int i = 0; i < 3; ++i) {
    if (n[i] != std::floor(n[i]) || n[i] < 1 || n[i] > kMaxSide)
      throw UsageError("--grid: expected three whole numbers 1 to 100000, got '" + a.grid + "'");
    g.size[i] = static_cast<std::int64_t>(n[i]);
  }
  if (a.spacing.find(',') == std::string::npos) {
    const double s = parse_number(a.spacing, "--spacing");
    g.spacing = {s, s, s};
  } else {
    g.spacing = parse_vec3(a.spacing, "--spacing");
  }
  for (int i = 0; i < 3; ++i)
    if (!(g.spacing[i] > 0)) throw UsageError("--spacing: must be positive");
  if (!a.origin.empty()) g.origin = parse_vec3(a.origin, "--origin");
  return g;
}

// A cube of max(W, H) voxels of the pixel spacing about the views' mean centre.
VolumeGeometry default_grid(const io::ViewList& list) {
  VolumeGeometry g;
  const std::int64_t n = std::max(list.width, list.height);
  g.size = {n, n, n};
  g.spacing = {list.pixel_spacing, list.pixel_spacing, list.pixel_spacing};
  Vec3 sum{0, 0, 0};
  for (const ViewRequest& r : list.views) {
    if (!r.center) return g;
    sum = sum + *r.center;
  }
  const Vec3 c = (1.0 / static_cast<double>(list.views.size())) * sum;
  const double half = (static_cast<double>(n) - 1) / 2 * list.pixel_spacing;
  g.origin = c - Vec3{half, half, half};
  return g;
}

void check_grid_memory(const VolumeGeometry& g) {
  const double bytes = static_cast<double>(g.size[0]) * static_cast<double>(g.size[1]) *
                       static_cast<double>(g.size[2]) * sizeof(float);
  if (bytes > static_cast<double>(available_memory())) {
    std::ostringstream s;
    s << "the grid " << g.size[0] << " x " << g.size[1] << " x " << g.size[2] << " needs "
      << format_bytes(bytes) << " for the volume alone, only "
      << format_bytes(static_cast<double>(available_memory())) << " available";
    throw Error(s.str());
  }
}

bool same_spacing(double a, double b) {
  return std::abs(a - b) <= 1e-6 * std::max(a, b);
}

// The images of the particles: from `stack` in order, or each from the stack its name gives
// (every stack read once), with the optics group's pixel size.
// A stack a STAR file names: as RELION finds it, from the working folder (its project's), else
// from the STAR file's own folder.
std::string stack_path(const std::string& name, const std::string& star) {
  const std::filesystem::path p(name);
  if (p.is_absolute() || std::filesystem::exists(p)) return name;
  const std::filesystem::path beside = std::filesystem::path(star).parent_path() / p;
  return std::filesystem::exists(beside) ? beside.string() : name;
}

std::vector<Image> particle_images(const io::ParticleList& list, const std::string& stack,
                                   const std::string& star) {
  const std::string where = "'" + star + "'";
  std::map<std::string, std::vector<Image>> stacks;
  const auto images_of = [&](const std::string& name) -> const std::vector<Image>& {
    const std::string path = stack.empty() ? stack_path(name, star) : name;
    auto it = stacks.find(path);
    if (it == stacks.end()) {
      io::protect_inputs(io::volume_files(path));
      it = stacks.emplace(path, io::read_stack(path, available_memory())).first;
    }
    return it->second;
  };
  const int size = list.optics.front().image_size;
  std::vector<Image> images;
  for (std::size_t i = 0; i < list.particles.size(); ++i) {
    const io::Particle& p = list.particles[i];
    const std::string& path = stack.empty() ? p.stack : stack;
    const std::vector<Image>& in = images_of(path);
    const std::size_t k = stack.empty() ? static_cast<std::size_t>(p.index - 1) : i;
    if (k >= in.size())
      throw Error(where + ", particle " + std::to_string(i + 1) + ": image " +
                  std::to_string(k + 1) + " of '" + path + "', which holds " +
                  std::to_string(in.size()));
    if (in[k].width != size || in[k].height != size)
      throw Error(where + ", particle " + std::to_string(i + 1) + ": '" + path + "' holds " +
                  std::to_string(in[k].width) + "x" + std::to_string(in[k].height) +
                  " images, the optics group " + std::to_string(size) + "x" + std::to_string(size));
    images.push_back(in[k]);
    images.back().pixel_spacing = list.optics_of(p).pixel_size;
  }
  if (!stack.empty() && images_of(stack).size() != list.particles.size())
    throw Error("the stack '" + stack + "' holds " + std::to_string(images_of(stack).size()) +
                " images, but " + where + " lists " + std::to_string(list.particles.size()));
  return images;
}

}  // namespace

// RELION particles (--geometry FILE.star): the grid --like, --grid, or RELION's own (a cube
// of the box size at the pixel size, origin 0: its centre of rotation is voxel N/2).
TomographyInput load_particles(const TomographyArgs& a, Progress& progress) {
  io::protect_inputs({a.geometry, a.spectrum.kernel_file});
  if (!a.like.empty()) io::protect_inputs(io::volume_files(a.like));
  if (!a.grid.empty() && a.spacing.empty()) throw UsageError("--grid needs --spacing S[,S,S]");
  progress.update("reading particles", 0);
  const io::ParticleList list = io::read_particles(a.geometry);
  const io::OpticsGroup& optics = list.optics.front();
  if (optics.image_size < 1 || !(optics.pixel_size > 0))
    throw Error("'" + a.geometry +
                "' gives no image size or pixel size (a RELION 3.0 file without them); write "
                "it in the 3.1 form with data_optics");
  TomographyInput in;
  if (!a.like.empty() || !a.grid.empty()) {
    in.grid = grid_from_flags(a);
  } else {
    in.grid.size = {optics.image_size, optics.image_size, optics.image_size};
    in.grid.spacing = {optics.pixel_size, optics.pixel_size, optics.pixel_size};
  }
  io::check_volume_output(in.grid, a.output);
  check_grid_memory(in.grid);
  progress.update("reading stack", 0);
  if (!a.stack.empty()) io::protect_inputs(io::volume_files(a.stack));
  in.images = particle_images(list, a.stack, a.geometry);
  for (const io::Particle& p : list.particles)
    in.views.push_back(relion_view(in.grid, p.pose, optics.image_size, optics.image_size,
                                   list.optics_of(p).pixel_size));
  if (a.ctf) in.ctfs = io::particle_ctfs(list, a.geometry);
  if (a.phase_flip)
    for (Ctf& c : in.ctfs) c.phase_flipped = true;
  in.description = std::to_string(in.views.size()) + " particles of " +
                   std::to_string(optics.image_size) + "x" + std::to_string(optics.image_size) +
                   " (" + a.geometry + ")";
  return in;
}

void add_tomography_options(CLI::App& cmd, TomographyArgs& a) {
  cmd.add_option("stack", a.stack,
                 "Projection stack W x H x V (.nrrd .nhdr .mha .mhd .nii .nii.gz .mrc .mrcs "
                 ".map .rec .tif .tiff); with a STAR file, optional: its images name their "
                 "stacks");
  cmd.add_option("--geometry", a.geometry,
                 "The stack's views: a view list (.json) or RELION particles (.star)")
      ->required();
  cmd.add_option("-o,--output", a.output,
                 "Output volume: .nrrd .nhdr .mha .mhd .nii .nii.gz .vtk .mrc .map .rec .tif")
      ->required();
  auto* like = cmd.add_option("--like", a.like, "Output grid: that of this volume file");
  auto* grid = cmd.add_option("--grid", a.grid, "Output grid size NX,NY,NZ (with --spacing)");
  like->excludes(grid);
  cmd.add_option("--spacing", a.spacing, "Voxel spacing S or SX,SY,SZ for --grid")->needs(grid);
  cmd.add_option("--origin", a.origin, "World position X,Y,Z of voxel 0 for --grid (default 0)")
      ->needs(grid);
  add_spectrum_flags(cmd, a.spectrum);
  cmd.add_flag("--ctf", a.ctf,
               "Each particle's CTF from --geometry FILE.star inside the projection "
               "(docs/cryo-em.md)");
  cmd.add_flag("--phase-flip", a.phase_flip,
               "With --ctf: the images were phase-flipped, |CTF| (also where the STAR file's "
               "optics say rlnCtfDataArePhaseFlipped 1)")
      ->needs("--ctf");
  cmd.add_option("--threads", a.threads, "Threads (default: all cores)");
  cmd.add_flag("-q,--quiet", a.quiet, "No progress or summary on stderr");
}

SpectrumOptions tomography_spectrum_options(const TomographyArgs& a) {
  return spectrum_options(a.spectrum, a.threads);
}

TomographyInput load_tomography(const TomographyArgs& a, bool grid_required, Progress& progress) {
  if (io::is_star_file(a.geometry)) return load_particles(a, progress);
  if (a.ctf) throw UsageError("--ctf applies the CTFs of --geometry FILE.star");
  if (a.stack.empty()) throw UsageError("give the stack: a view list does not name its images");
  // Step 1: inputs protected; the grid and the output checked before anything is read.
  io::protect_inputs(io::volume_files(a.stack));
  io::protect_inputs({a.geometry, a.spectrum.kernel_file});
  if (!a.like.empty()) io::protect_inputs(io::volume_files(a.like));
  if (grid_required && a.like.empty() && a.grid.empty())
    throw UsageError("give the output grid: --like VOLUME or --grid NX,NY,NZ --spacing S");
  if (!a.grid.empty() && a.spacing.empty()) throw UsageError("--grid needs --spacing S[,S,S]");
  const bool flags_grid = !a.like.empty() || !a.grid.empty();
  TomographyInput in;
  if (flags_grid) in.grid = grid_from_flags(a);

  // Step 2: the view list, and the stack's header against it.
  progress.update("reading views", 0);
  const io::ViewList list = io::read_view_list(a.geometry);
  if (!flags_grid) in.grid = default_grid(list);
  io::check_volume_output(in.grid, a.output);
  check_grid_memory(in.grid);
  const io::StackInfo info = io::read_stack_info(a.stack);
  if (info.width != list.width || info.height != list.height) {
    std::ostringstream s;
    s << "the stack '" << a.stack << "' holds images of " << info.width << "x" << info.height
      << ", but '" << a.geometry << "' gives views of " << list.width << "x" << list.height;
    throw Error(s.str());
  }
  if (info.views != static_cast<int>(list.views.size()))
    throw Error("the stack '" + a.stack + "' holds " + std::to_string(info.views) +
                " views, but '" + a.geometry + "' lists " + std::to_string(list.views.size()));
  if (!same_spacing(info.pixel_spacing, list.pixel_spacing)) {
    std::ostringstream s;
    s.precision(9);
    s << "the stack '" << a.stack << "' has pixel spacing " << info.pixel_spacing << ", but '"
      << a.geometry << "' gives " << list.pixel_spacing;
    throw Error(s.str());
  }

  // Step 3: the pixels (finite, or refused), with the view list's pixel spacing.
  progress.update("reading stack", 0);
  in.images = io::read_stack(a.stack, available_memory());
  for (Image& img : in.images) img.pixel_spacing = list.pixel_spacing;
  in.views = io::resolve_views(list, in.grid);
  in.description = std::to_string(in.views.size()) + " views of " + std::to_string(list.width) +
                   "x" + std::to_string(list.height) + " (" + a.stack + ")";
  return in;
}

}  // namespace fvr::cli
