// The subcommands of the fvr binary.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <utility>

#include "fvr/io/source.h"
#include "fvr/kernel.h"
#include "fvr/volume.h"
#include "progress.h"

namespace fvr::cli {

// Where the volume comes from, and what is done to it on loading.
struct SourceArgs {
  std::string input;  // file or DICOM folder; empty: a phantom
  std::string phantom = "shepp-logan";
  int size_3d = 128;
  bool hu = false;
  double mu_water = 0.0194;  // per mm
  std::string background;    // "", "auto" or a number
  std::optional<double> nan_as;
};
void add_source_options(CLI::App& cmd, SourceArgs& args);
// The flags as the pipeline's source options; fvr::UsageError naming a flag whose value is
// wrong.
io::SourceOptions source_options(const SourceArgs& args);
// Reads or builds the scalar volume (io::load_volume), refusing (fvr::Error) what does not fit
// in memory, and applies --nan-as, --hu and --background.
Volume load_volume(const SourceArgs& args, Progress& progress, std::string* description);
// io::load_source with progress shown; errors worded with the flags' names.
io::Source load_source(const io::SourceOptions& options, Progress& progress);

void add_render_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_filter_command(CLI::App& app);
void add_view_command(CLI::App& app);
// Reads a filter written by fvr filter design (io::read_filter_file).
std::pair<Kernel, double> read_kernel_file(const std::string& path);
void add_find_command(CLI::App& app);
void add_backproject_command(CLI::App& app);
void add_reconstruct_command(CLI::App& app);
void add_phantom_command(CLI::App& app);

}  // namespace fvr::cli
