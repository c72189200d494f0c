// fvr: Fourier volume rendering from the command line.
// Exit status: 0 success, 1 runtime error (input, memory, output), 2 usage error.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <new>

#include <cstring>
#include <optional>

#include "commands.h"
#include "fvr/error.h"
#include "wisdom_cache.h"
#ifdef FVR_HAVE_MPI
#include "mpi_session.h"
#endif

namespace {

// Under mpiexec every rank has the same error (the distributed steps agree on them): rank 0
// prints it.
bool prints() {
#ifdef FVR_HAVE_MPI
  return fvr::cli::mpi_rank() == 0;
#else
  return true;
#endif
}

}  // namespace

int main(int argc, char** argv) {
#ifdef FVR_HAVE_MPI
  const fvr::cli::MpiSession mpi(argc, argv);
  if (fvr::cli::mpi_size() > 1 &&
      !(argc > 1 && (std::strcmp(argv[1], "render") == 0 || std::strcmp(argv[1], "bench") == 0))) {
    if (prints())
      std::fprintf(stderr,
                   "fvr: error: only fvr render and fvr bench run distributed; run %s on one "
                   "process\n",
                   argc > 1 ? argv[1] : "fvr");
    return 2;
  }
#endif
  CLI::App app{"fvr: Fourier volume rendering (Malzbender 1993): fast, exact X-ray projections"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "fvr 0.1.0");
  fvr::cli::add_render_command(app);
  fvr::cli::add_info_command(app);
  fvr::cli::add_bench_command(app);
  fvr::cli::add_filter_command(app);
  fvr::cli::add_view_command(app);
  fvr::cli::add_find_command(app);
  fvr::cli::add_backproject_command(app);
  fvr::cli::add_reconstruct_command(app);
  fvr::cli::add_phantom_command(app);
  try {
    fvr::cli::load_wisdom();
    std::optional<fvr::cli::SaveWisdomOnExit> save;
    if (prints()) save.emplace();  // one writer of the cache
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (prints()) std::fprintf(stderr, "fvr: error: %s\nRun with --help for usage.\n", e.what());
    return 2;
  } catch (const fvr::UsageError& e) {
    if (prints()) std::fprintf(stderr, "fvr: error: %s\n", e.what());
    return 2;
  } catch (const fvr::Error& e) {
    if (prints()) std::fprintf(stderr, "fvr: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    if (prints()) std::fprintf(stderr, "fvr: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    if (prints()) std::fprintf(stderr, "fvr: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
