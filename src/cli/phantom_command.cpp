// fvr phantom: writes a built-in phantom (the volume fvr render --phantom NAME renders) to a
// volume file, so that reconstructions can be compared with the true volume.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/io/volume_io.h"

namespace fvr::cli {

namespace {

struct PhantomArgs {
  SourceArgs source;
  std::string output;
  bool quiet = false;
};

void run(const PhantomArgs& a) {
  // Step 1: the name, the size and the output checked before the volume is built
  const std::string& name = a.source.phantom;
  if (name != "shepp-logan" && name != "modified-shepp-logan" && name != "blobs")
    throw UsageError("unknown phantom '" + name +
                     "' (choose shepp-logan, modified-shepp-logan or blobs)");
  source_options(a.source);
  const int n = a.source.size_3d;
  const double o = -(n - 1) / 2.0;
  io::check_volume_output(VolumeGeometry{{n, n, n}, {1, 1, 1}, {o, o, o}, Mat3{}}, a.output);

  // Step 2: the same volume fvr render --phantom NAME --size-3d N builds, written atomically
  Progress progress(a.quiet);
  std::string what;
  const Volume volume = load_volume(a.source, progress, &what);
  io::write_volume(volume, a.output);
  char line[1024];
  std::snprintf(line, sizeof line, "wrote the %s in %.2f s -> %s", what.c_str(), progress.seconds(),
                a.output.c_str());
  progress.summary(line);
}

}  // namespace

void add_phantom_command(CLI::App& app) {
  auto args = std::make_shared<PhantomArgs>();
  auto* cmd = app.add_subcommand("phantom", "Write a built-in phantom volume to a file");
  cmd->add_option("name", args->source.phantom,
                  "Phantom: shepp-logan, modified-shepp-logan or blobs")
      ->required();
  cmd->add_option("--size-3d", args->source.size_3d, "Grid size N of the N^3 phantom")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output,
                  "Output volume: .nrrd .nhdr .mha .mhd .nii .nii.gz .vtk .mrc .map .rec")
      ->required();
  cmd->add_flag("-q,--quiet", args->quiet, "No progress or summary on stderr");
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
