// fvr info: what a volume file holds, and the memory its spectrum will need.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"

namespace fvr::cli {

namespace {

void print_vec(const char* label, Vec3 v) {
  std::printf("%-12s %g %g %g\n", label, v.x, v.y, v.z);
}

void run(const SourceArgs& a) {
  Progress progress(true);
  if (!a.input.empty()) {
    const io::VolumeInfo info = io::read_volume_info(a.input);
    std::printf("%-12s %s\n", "path", info.path.c_str());
    std::printf("%-12s %s\n", "format", info.format.c_str());
    if (info.slice_count > 0) std::printf("%-12s %d files\n", "series", info.slice_count);
    std::printf("%-12s %s, %d component%s, %d-D\n", "pixel", info.component_type.c_str(),
                info.components, info.components == 1 ? "" : "s", info.dimensions);
  }
  std::string what;
  const Volume v = load_volume(a, progress, &what);
  std::printf("%-12s %lld x %lld x %lld voxels\n", "size", static_cast<long long>(v.size[0]),
              static_cast<long long>(v.size[1]), static_cast<long long>(v.size[2]));
  print_vec("spacing", v.spacing);
  print_vec("origin", v.origin);
  for (int r = 0; r < 3; ++r)
    std::printf("%-12s %g %g %g\n", r == 0 ? "direction" : "", v.direction.m[r][0],
                v.direction.m[r][1], v.direction.m[r][2]);
  const auto [lo, hi] = value_range(v);
  std::printf("%-12s %g .. %g\n", "values", lo, hi);
  std::printf("%-12s %s (float32)\n", "volume", format_bytes(v.voxel_count() * 4.0).c_str());
  const Settings s = choose_settings({});
  SpectrumOptions fine;
  fine.tolerance = 1e-5;
  const Settings t = choose_settings(fine);
  std::printf("%-12s %s (default: %s w=%d, pad %.2g, %s); %s at --tolerance 1e-5\n", "spectrum",
              format_bytes(Spectrum::estimate_bytes(v.size, s)).c_str(),
              to_string(s.kernel).c_str(), s.width, s.oversampling, to_string(s.precision).c_str(),
              format_bytes(Spectrum::estimate_bytes(v.size, t)).c_str());
  std::printf("%-12s %s\n", "available",
              format_bytes(static_cast<double>(available_memory())).c_str());
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<SourceArgs>();
  auto* cmd = app.add_subcommand("info", "Print what a volume holds and the memory it needs");
  add_source_options(*cmd, *args);
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
