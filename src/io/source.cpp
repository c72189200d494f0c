// The pipeline's source: read or build, prepare, make the channels.
#include "fvr/io/source.h"

#include <cmath>
#include <cstdio>

#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/percentile.h"
#include "fvr/phantom.h"

namespace fvr::io {

namespace {

constexpr const char* kChannel[3] = {"red", "green", "blue"};

std::string size_text(const std::array<std::int64_t, 3>& n) {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

void report(const SourceProgress& progress, const std::string& stage) {
  if (progress) progress(stage, 0);
}

void check_options(const SourceOptions& o) {
  if (o.nan_as && !std::isfinite(*o.nan_as))
    throw UsageError("the replacement of non-finite voxels must be finite");
  if (!std::isfinite(o.mu_water) || o.mu_water <= 0)
    throw UsageError("the attenuation of water must be a positive number");
  if (o.background == SourceOptions::Background::value && !std::isfinite(o.background_value))
    throw UsageError("the background must be a finite number");
}

}  // namespace

NonFiniteVoxels::NonFiniteVoxels(const std::string& what, std::int64_t count)
    : Error(what + " has " + std::to_string(count) + " NaN or infinite voxels"), count_(count) {}

bool has_colour(const SourceOptions& o) {
  if (!o.colormap.empty() || o.transfer_function) return true;
  if (o.input.empty()) return false;
  try {
    return read_volume_info(o.input).components == 3;
  } catch (const Error&) {
    return false;  // reading the scalar volume reports it
  }
}

void prepare_volume(Volume& v, const SourceOptions& o, const std::string& what) {
  check_options(o);
  // Step 1: non-finite voxels.
  if (const auto bad = count_nonfinite(v); bad > 0) {
    if (!o.nan_as) throw NonFiniteVoxels(what, static_cast<std::int64_t>(bad));
    replace_nonfinite(v, static_cast<float>(*o.nan_as));
  }
  // Step 2: units and background.
  if (o.hu) hounsfield_to_attenuation(v, o.mu_water);
  if (o.background == SourceOptions::Background::border_median) subtract(v, border_median(v));
  if (o.background == SourceOptions::Background::value) subtract(v, o.background_value);
}

Volume load_volume(const SourceOptions& o, const SourceProgress& progress,
                   std::string* description) {
  check_options(o);
  Volume vol;
  if (o.input.empty()) {
    // Step 1a: the built-in phantom, refused before allocating when it cannot fit.
    if (o.phantom_size < 8 || o.phantom_size > 4096)
      throw UsageError("the phantom's size must be 8 to 4096 voxels, not " +
                       std::to_string(o.phantom_size));
    const double n = o.phantom_size;
    require_memory(n * n * n * 4, 0, "a " + std::to_string(o.phantom_size) + "^3 phantom");
    report(progress, "building phantom");
    vol = make_phantom(o.phantom, o.phantom_size);
    if (description) *description = o.phantom + " phantom " + std::to_string(o.phantom_size) + "^3";
  } else {
    // Step 1b: the file, its files protected from being overwritten.
    report(progress, "reading");
    protect_inputs(volume_files(o.input));
    vol = read_volume(o.input, available_memory());
    if (description) *description = o.input + " (" + size_text(vol.size) + ")";
  }
  // Step 2: voxels, units and background.
  prepare_volume(vol, o);
  return vol;
}

Source load_source(const SourceOptions& o, const SourceProgress& progress) {
  Source s;
  if (!has_colour(o)) {
    s.channels.push_back(load_volume(o, progress, &s.description));
    return s;
  }
  // A 3-component file is its own three channels.
  const bool mapped = !o.colormap.empty() || o.transfer_function;
  if (!mapped) {
    check_options(o);
    report(progress, "reading");
    protect_inputs(volume_files(o.input));
    s.channels = read_volume_channels(o.input, available_memory());
    if (s.channels.size() != 3) throw Error("'" + o.input + "' is not a 3-component volume");
    for (int c = 0; c < 3; ++c)
      prepare_volume(s.channels[c], o, std::string("the ") + kChannel[c] + " channel");
    s.description = o.input + " (" + size_text(s.channels[0].size) + ", 3 components)";
    s.colour = "colour: the file's 3 components";
    return s;
  }
  // A scalar volume through the transfer function or the colour map.
  if (!o.transfer_function) colormap(o.colormap, 0, 1);  // an unknown name fails before reading
  const Volume vol = load_volume(o, progress, &s.description);
  TransferFunction tf;
  char how[160];
  if (o.transfer_function) {
    tf = *o.transfer_function;
    std::snprintf(how, sizeof how, "transfer function %s", o.transfer_function_name.c_str());
  } else {
    const auto [lo, hi] = percentile_range(vol.data);
    tf = colormap(o.colormap, lo, hi);
    std::snprintf(how, sizeof how, "colour map %s over %g..%g", o.colormap.c_str(), lo, hi);
  }
  s.colour = how;
  report(progress, "transfer function");
  std::array<Volume, 3> rgb = apply_transfer_function(vol, tf);
  for (Volume& channel : rgb) s.channels.push_back(std::move(channel));
  return s;
}

}  // namespace fvr::io
