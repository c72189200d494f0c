// Projector: A from the projection's own steps at a fixed period, A^T from the back-projection.
#include "fvr/projector.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "fvr/error.h"
#include "fvr/threads.h"
#include "tomography/backprojection_grid.h"
#include "view/quadrature/quadrature_view.h"

namespace fvr {

struct Projector::Impl {
  VolumeGeometry geometry;
  std::vector<View> views;
  SpectrumOptions options;
  Settings settings;
  Kernel kernel;
  int threads;
  std::vector<std::size_t> offsets;  // views.size() + 1
};

Projector::Projector(const VolumeGeometry& grid, std::vector<View> views,
                     const SpectrumOptions& options) {
  detail::check_grid(grid);
  if (options.transform != Transform::fourier)
    throw UsageError("the projector works on the Fourier spectrum only");
  Settings settings;
  Kernel kernel = detail::resolve_kernel(options, settings);
  std::vector<std::size_t> offsets{0};
  for (const View& v : views) {
    if (v.width <= 0 || v.height <= 0) throw UsageError("image size must be at least 1x1");
    offsets.push_back(offsets.back() + static_cast<std::size_t>(v.width) * v.height);
  }
  SpectrumOptions opt = options;
  opt.progress = nullptr;
  const int threads = options.threads > 0 ? options.threads : hardware_threads();
  impl_ = std::make_unique<Impl>(Impl{grid, std::move(views), std::move(opt), settings,
                                      std::move(kernel), threads, std::move(offsets)});
}

Projector::~Projector() = default;
Projector::Projector(Projector&&) noexcept = default;
Projector& Projector::operator=(Projector&&) noexcept = default;

std::size_t Projector::volume_size() const {
  return static_cast<std::size_t>(impl_->geometry.voxel_count());
}
std::size_t Projector::stack_size() const {
  return impl_->offsets.back();
}
std::size_t Projector::offset(std::size_t view) const {
  return impl_->offsets.at(view);
}
const VolumeGeometry& Projector::geometry() const {
  return impl_->geometry;
}
const std::vector<View>& Projector::views() const {
  return impl_->views;
}
const Settings& Projector::settings() const {
  return impl_->settings;
}

namespace {

template <typename S>
void check_finite(const S* data, std::size_t n, const char* what) {
  const auto bad = std::count_if(data, data + n, [](S v) { return !std::isfinite(v); });
  if (bad > 0)
    throw Error(std::string("the ") + what + " has " + std::to_string(bad) +
                " NaN or infinite values");
}

template <typename T, typename S>
void forward_in(const Projector::Impl& p, const S* volume, S* stack) {
  require_memory(Spectrum::estimate_bytes(p.geometry.size, p.settings), p.options.memory_limit,
                 "the " + to_string(p.settings.precision) + " spectrum");
  const auto grid = detail::build_spectrum_grid<T, S>(p.geometry, volume, p.kernel, p.settings,
                                                      p.threads, p.options);
  for (std::size_t i = 0; i < p.views.size(); ++i) {
    if (p.settings.quadrature == Quadrature::gauss)
      detail::quadrature_image(*grid, p.kernel, p.geometry, p.views[i], ProjectOptions{},
                               detail::quadrature_tolerance(p.options), p.threads,
                               p.options.memory_limit, stack + p.offsets[i]);
    else
      detail::project_linear<T, S>(*grid, p.kernel, p.geometry, p.views[i], p.settings.period,
                                   p.threads, p.options.memory_limit, stack + p.offsets[i]);
  }
}

template <typename T, typename S>
void adjoint_in(const Projector::Impl& p, const S* stack, S* volume) {
  detail::AdjointGrid<T> grid(p.geometry, p.settings, p.kernel, p.threads, p.options.memory_limit,
                              p.options.premultiply);
  grid.tolerance = detail::quadrature_tolerance(p.options);
  for (std::size_t i = 0; i < p.views.size(); ++i)
    grid.add_adjoint(p.views[i], stack + p.offsets[i]);
  grid.finish(volume, true);
}

template <typename S>
void forward_any(const Projector::Impl& p, const S* volume, S* stack) {
  check_finite(volume, static_cast<std::size_t>(p.geometry.voxel_count()), "volume");
  if (p.settings.precision == Precision::single)
    forward_in<float>(p, volume, stack);
  else
    forward_in<double>(p, volume, stack);
}

template <typename S>
void adjoint_any(const Projector::Impl& p, const S* stack, S* volume) {
  check_finite(stack, p.offsets.back(), "stack");
  if (p.settings.precision == Precision::single)
    adjoint_in<float>(p, stack, volume);
  else
    adjoint_in<double>(p, stack, volume);
}

}  // namespace

void Projector::forward(const double* volume, double* stack) const {
  forward_any(*impl_, volume, stack);
}
void Projector::forward(const float* volume, float* stack) const {
  forward_any(*impl_, volume, stack);
}
void Projector::adjoint(const double* stack, double* volume) const {
  adjoint_any(*impl_, stack, volume);
}
void Projector::adjoint(const float* stack, float* volume) const {
  adjoint_any(*impl_, stack, volume);
}

}  // namespace fvr
