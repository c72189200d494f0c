// The pipeline's renderer: spectra (or volumes) per channel, views rendered channel by channel.
#include "fvr/renderer.h"

#include <algorithm>
#include <cstdio>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/raysum.h"

namespace fvr {

namespace {

constexpr const char* kChannel[3] = {"red", "green", "blue"};

}  // namespace

void RenderReport::add(const ProjectStats& stats) {
  ++projections;
  skipped_fraction += (stats.skipped_fraction - skipped_fraction) / projections;
  error_bound = std::max(error_bound, stats.error_bound);
  tolerance_met = tolerance_met && stats.tolerance_met;
}

std::string describe_settings(const Spectrum& spectrum) {
  return describe_settings(spectrum.settings(), spectrum.kernel());
}

std::string describe_settings(const Settings& s, const Kernel& kernel) {
  char pad[32];
  std::snprintf(pad, sizeof pad, "%.2f", s.oversampling);
  return kernel.name() + ", pad " + pad + ", " + to_string(s.precision) +
         (s.transform == Transform::hartley ? ", hartley" : "");
}

ProjectOptions with_default_cutoff(ProjectOptions project, const VolumeGeometry& geometry) {
  if (project.filter.kind == FrequencyFilter::Kind::highboost && project.filter.f1 == 0)
    project.filter.f1 = 1 / (8 * geometry.min_spacing());
  return project;
}

Renderer::Renderer(std::vector<Volume> channels, const RenderOptions& options)
    : options_(options), channels_(channels.size()) {
  // Step 1: one or three channels of one grid.
  if (channels.size() != 1 && channels.size() != 3)
    throw UsageError("a renderer takes one channel or three, not " +
                     std::to_string(channels.size()));
  geometry_ = channels[0].geometry();
  for (const Volume& c : channels)
    if (c.size != geometry_.size || c.spacing.x != geometry_.spacing.x ||
        c.spacing.y != geometry_.spacing.y || c.spacing.z != geometry_.spacing.z)
      throw UsageError("the channels of a colour volume must share one grid");
  if (options_.method == RenderMethod::raysum) {
    volumes_ = std::move(channels);
    return;
  }
  // Step 2: the three spectra must fit together before the first is built.
  if (channels_ == 3)
    require_memory(3 * Spectrum::estimate_bytes(geometry_.size, choose_settings(options_.spectrum)),
                   options_.spectrum.memory_limit, "the three colour spectra");
  // Step 3: each spectrum, its channel volume freed once the spectrum holds it.
  for (std::size_t c = 0; c < channels_; ++c) {
    build(channels[c], c);
    channels[c] = Volume();
  }
}

Renderer::Renderer(const Volume& volume, const RenderOptions& options)
    : options_(options), channels_(1), geometry_(volume.geometry()) {
  if (options_.method == RenderMethod::raysum)
    volumes_.push_back(volume);
  else
    build(volume, 0);
}

void Renderer::build(const Volume& volume, std::size_t channel) {
  SpectrumOptions o = options_.spectrum;
  if (channels_ == 3 && options_.spectrum.progress)
    o.progress = [this, channel](const std::string& stage, double f) {
      options_.spectrum.progress(std::string(kChannel[channel]) + ": " + stage, f);
    };
  spectra_.push_back(std::make_shared<const Spectrum>(volume, o));
}

const Spectrum* Renderer::spectrum(std::size_t c) const {
  return c < spectra_.size() ? spectra_[c].get() : nullptr;
}

std::string Renderer::describe() const {
  return spectra_.empty() ? "raysum" : describe_settings(*spectra_[0]);
}

ProjectOptions Renderer::resolved(ProjectOptions project) const {
  return with_default_cutoff(std::move(project), geometry_);
}

std::vector<Image> Renderer::render(const View& view, RenderReport* report) const {
  return render(view, options_.project, report);
}

std::vector<Image> Renderer::render(const View& view, const ProjectOptions& project,
                                    RenderReport* report) const {
  std::vector<Image> images;
  images.reserve(channels_);
  if (spectra_.empty()) {
    if (project.lighting.active())
      throw UsageError("depth cueing and shading need the Fourier method, not the raysum");
    for (const Volume& v : volumes_) images.push_back(raysum(v, view, options_.threads));
    return images;
  }
  const ProjectOptions p = resolved(project);
  for (const auto& s : spectra_) {
    ProjectStats stats;
    images.push_back(s->project(view, p, &stats));
    if (report) report->add(stats);
  }
  return images;
}

void Renderer::render(const std::vector<View>& views,
                      const std::function<void(std::size_t, std::vector<Image>&&)>& sink,
                      RenderReport* report) const {
  for (std::size_t i = 0; i < views.size(); ++i) sink(i, render(views[i], report));
}

}  // namespace fvr
