// The renderer of the pipeline (source -> renderer -> sink): projections of one volume (scalar)
// or of three channel volumes (colour, paper section 6), by the Fourier projection-slice
// method or by the spatial ray sum, one view or a batch.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fvr/filter.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/view_sets.h"
#include "fvr/volume.h"

namespace fvr {

enum class RenderMethod { fourier, raysum };

struct RenderOptions {
  RenderMethod method = RenderMethod::fourier;
  // Fourier: the settings of every channel's spectrum (its progress callback sees each
  // channel's stages, prefixed "red: ", "green: ", "blue: " for three channels).
  SpectrumOptions spectrum;
  // Fourier: the default options of each projection. A highboost filter with cut-off 0 gets
  // the volume's default, a quarter of the voxels' Nyquist frequency: 1 / (8 · min spacing).
  ProjectOptions project;
  int threads = 0;  // raysum; the spectra take theirs from `spectrum`
};

// What the views rendered so far reported (Fourier only; zeros for raysum).
struct RenderReport {
  std::size_t projections = 0;  // images rendered, channels counted apart
  double skipped_fraction = 0;  // energy thresholding: mean over the projections
  double error_bound = 0;       // energy thresholding: the largest
  bool tolerance_met = true;    // false if any view's rule did not bound it (ProjectStats)
  void add(const ProjectStats& stats);
};

// "kaiser-bessel w=4 beta=9.20, pad 2.00, float" (", hartley" for the Hartley path): the one
// text that describes a spectrum's settings to a user (fvr render, fvr bench, the viewer).
std::string describe_settings(const Spectrum& spectrum);
std::string describe_settings(const Settings& settings, const Kernel& kernel);

// Projection options with a highboost filter's cut-off 0 replaced by the volume's default, a
// quarter of the voxels' Nyquist frequency: 1 / (8 · min spacing).
ProjectOptions with_default_cutoff(ProjectOptions project, const VolumeGeometry& geometry);

class Renderer {
 public:
  // One channel (scalar) or three (red, green, blue), all of one geometry; otherwise
  // fvr::UsageError. Fourier: builds each channel's spectrum (three are checked against the
  // memory limit together, before any is built), freeing each channel volume once its
  // spectrum holds it. Raysum: keeps the volumes.
  Renderer(std::vector<Volume> channels, const RenderOptions& options);
  // One scalar volume, read but not kept (Fourier) or copied (raysum).
  Renderer(const Volume& volume, const RenderOptions& options);

  std::size_t channels() const { return channels_; }
  const VolumeGeometry& geometry() const { return geometry_; }
  const RenderOptions& options() const { return options_; }
  // The spectrum of channel c (Fourier), else nullptr.
  const Spectrum* spectrum(std::size_t c = 0) const;
  // describe_settings of the spectra, or "raysum".
  std::string describe() const;

  // One image per channel of the view, with the options' projection options or `project`.
  // Thread-safe; `report` (optional) accumulates what the projections reported.
  std::vector<Image> render(const View& view, RenderReport* report = nullptr) const;
  std::vector<Image> render(const View& view, const ProjectOptions& project,
                            RenderReport* report = nullptr) const;

  // Renders the views in order, one at a time with all threads, handing each view's images
  // to `sink` (index, channels) as they are done.
  void render(const std::vector<View>& views,
              const std::function<void(std::size_t, std::vector<Image>&&)>& sink,
              RenderReport* report = nullptr) const;

 private:
  void build(const Volume& volume, std::size_t channel);
  ProjectOptions resolved(ProjectOptions project) const;

  RenderOptions options_;
  std::size_t channels_ = 0;
  VolumeGeometry geometry_;
  std::vector<std::shared_ptr<const Spectrum>> spectra_;  // Fourier
  std::vector<Volume> volumes_;                           // raysum
};

}  // namespace fvr
