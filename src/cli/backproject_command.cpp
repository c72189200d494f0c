// fvr backproject: the exact adjoint of the projection (fvr::Backprojection) applied to a stack.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "fvr/backprojection.h"
#include "fvr/io/volume_io.h"
#include "tomography.h"

namespace fvr::cli {

namespace {

void run(const TomographyArgs& a) {
  // Every flag and input checked, the stack read
  SpectrumOptions options = tomography_spectrum_options(a);
  Progress progress(a.quiet);
  TomographyInput in = load_tomography(a, true, progress);
  options.progress = [&](const std::string& stage, double f) { progress.update(stage, f); };

  // The adjoint, view by view, finished once
  Backprojection plan(in.grid, options);
  for (std::size_t i = 0; i < in.views.size(); ++i) {
    plan.add(in.views[i], in.images[i], in.ctfs.empty() ? Ctf{} : in.ctfs[i]);
    in.images[i] = Image();  // freed once spread
    progress.update("back-projecting", (i + 1.0) / in.views.size());
  }
  const Volume volume = plan.finish();
  io::write_volume(volume, a.output);

  const Settings& s = plan.settings();
  char line[1024];
  std::snprintf(line, sizeof line,
                "back-projected %s onto %lldx%lldx%lld (%s w=%d, pad %.2g, %s) in %.2f s -> %s",
                in.description.c_str(), static_cast<long long>(in.grid.size[0]),
                static_cast<long long>(in.grid.size[1]), static_cast<long long>(in.grid.size[2]),
                to_string(s.kernel).c_str(), s.width, s.oversampling,
                to_string(s.precision).c_str(), progress.seconds(), a.output.c_str());
  progress.summary(line);
}

}  // namespace

void add_backproject_command(CLI::App& app) {
  auto args = std::make_shared<TomographyArgs>();
  auto* cmd = app.add_subcommand("backproject",
                                 "Apply the exact adjoint of the projection to a stack of views");
  add_tomography_options(*cmd, *args);
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
