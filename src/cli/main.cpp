// fvr: Fourier volume rendering from the command line.
// Exit status: 0 success, 1 runtime error (input, memory, output), 2 usage error.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <new>

#include "commands.h"
#include "fvr/error.h"
#include "wisdom_cache.h"

int main(int argc, char** argv) {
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
    const fvr::cli::SaveWisdomOnExit save;
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "fvr: error: %s\nRun with --help for usage.\n", e.what());
    return 2;
  } catch (const fvr::UsageError& e) {
    std::fprintf(stderr, "fvr: error: %s\n", e.what());
    return 2;
  } catch (const fvr::Error& e) {
    std::fprintf(stderr, "fvr: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "fvr: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fvr: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
