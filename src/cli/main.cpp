// fvr: Fourier volume rendering from the command line.
// Exit status: 0 success, 1 runtime error (input, memory, output), 2 usage error.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <new>

#include <cstring>
#include <exception>
#include <optional>

#include "commands.h"
#include "fvr/error.h"
#include "parse.h"
#include "wisdom_cache.h"
#ifdef FVR_HAVE_MPI
#include "fvr/mpi/distributed.h"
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

// A launch this fvr cannot run: its exit status (2), with the message printed; 0 otherwise.
#ifdef FVR_HAVE_MPI
int refused_launch(const fvr::cli::MpiSession& mpi, int argc, char** argv) {
  if (!mpi.consistent()) {
    if (prints())
      std::fprintf(stderr,
                   "fvr: error: the %d ranks were given different arguments; a distributed "
                   "command needs the same one on every rank (set FVR_NO_MPI=1 to run separate "
                   "commands)\n",
                   fvr::cli::mpi_size());
    return 2;
  }
  if (fvr::cli::mpi_size() > 1 && argc > 1 && argv[1][0] != '-' &&
      std::strcmp(argv[1], "render") != 0 && std::strcmp(argv[1], "bench") != 0) {
    if (prints())
      std::fprintf(stderr,
                   "fvr: error: only fvr render and fvr bench run distributed; run %s on one "
                   "process\n",
                   argv[1]);
    return 2;
  }
  return 0;
}
#else
int refused_launch() {
  // Launched by mpiexec, a build without MPI would run R copies of the same work
  for (const char* size : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* v = std::getenv(size); v && std::atoi(v) > 1) {
      const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
      if (!rank) rank = std::getenv("PMI_RANK");
      if (!rank || std::atoi(rank) == 0)
        std::fprintf(stderr,
                     "fvr: error: this fvr was built without MPI (Debian: libopenmpi-dev "
                     "libfftw3-mpi-dev); run it as one process\n");
      return 2;
    }
  return 0;
}
#endif

void add_commands(CLI::App& app) {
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
}

// Parses and runs the command (its callback), with the FFTW wisdom cache loaded and saved.
void run(CLI::App& app, int argc, char** argv) {
  fvr::cli::load_wisdom();
  std::optional<fvr::cli::SaveWisdomOnExit> save;
  if (prints()) save.emplace();  // one writer of the cache
#ifdef FVR_HAVE_MPI
  try {
    app.parse(argc, argv);
  } catch (const CLI::Error&) {
    throw;  // the same on every rank: the same arguments, before any MPI step
  } catch (...) {
    // One rank's own error (a check of its files, say): agreed with the others, which are at
    // their next step's agreement, so that every rank ends with it
    if (fvr::cli::mpi_launched() && !fvr::error_agreed())
      fvr::collective(MPI_COMM_WORLD,
                      [e = std::current_exception()] { std::rethrow_exception(e); });
    throw;
  }
#else
  app.parse(argc, argv);
#endif
}

// The exit status of a failure, its message printed (on rank 0 under mpiexec).
int exit_status(CLI::App& app, const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const CLI::CallForHelp& e) {
    return prints() ? app.exit(e) : 0;
  } catch (const CLI::CallForAllHelp& e) {
    return prints() ? app.exit(e) : 0;
  } catch (const CLI::CallForVersion& e) {
    return prints() ? app.exit(e) : 0;
  } catch (const CLI::ParseError& e) {
    if (prints()) std::fprintf(stderr, "fvr: error: %s\nRun with --help for usage.\n", e.what());
    return 2;
  } catch (const fvr::OptionError& e) {
    if (prints()) std::fprintf(stderr, "fvr: error: %s\n", fvr::cli::flag_message(e).c_str());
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
}

}  // namespace

int main(int argc, char** argv) {
#ifdef FVR_HAVE_MPI
  const fvr::cli::MpiSession mpi(argc, argv);
  if (const int status = refused_launch(mpi, argc, argv)) return status;
#else
  if (const int status = refused_launch()) return status;
#endif
  CLI::App app{"fvr: Fourier volume rendering (Malzbender 1993): fast, exact X-ray projections"};
  add_commands(app);
  try {
    run(app, argc, argv);
  } catch (...) {
    return exit_status(app, std::current_exception());
  }
  return 0;
}
