// Projector: A from the projection's own steps at a fixed period, A^T from the back-projection.
#include "fvr/projector.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "fvr/error.h"
#include "fvr/threads.h"
#include "tomography/backprojection_grid.h"
#include "view/quadrature/quadrature_view.h"
#include "view/view_slice.h"

namespace fvr {

struct Projector::Impl {
  detail::TransformPlan plan;
  std::vector<View> views;
  SpectrumOptions options;
  std::vector<std::size_t> offsets;  // views.size() + 1
  std::vector<Ctf> ctfs;             // none, or one per view
  int derivative = 0;                // ProjectOptions::derivative
};

Projector::Projector(const VolumeGeometry& grid, std::vector<View> views,
                     const SpectrumOptions& options, std::vector<Ctf> ctfs, int derivative) {
  detail::check_grid(grid);
  if (options.transform != Transform::fourier)
    throw UsageError("the projector works on the Fourier spectrum only");
  detail::TransformPlan plan(grid, options);
  std::vector<std::size_t> offsets{0};
  for (const View& v : views) {
    if (v.width <= 0 || v.height <= 0) throw UsageError("image size must be at least 1x1");
    offsets.push_back(offsets.back() + static_cast<std::size_t>(v.width) * v.height);
  }
  SpectrumOptions opt = options;
  opt.progress = nullptr;
  if (!ctfs.empty() && ctfs.size() != views.size())
    throw UsageError(std::to_string(ctfs.size()) + " CTFs for " + std::to_string(views.size()) +
                     " views");
  for (const Ctf& c : ctfs) {
    if (!c.enabled) continue;
    c.check();
    if (plan.settings.quadrature != Quadrature::gauss)
      throw UsageError("the CTF acts on the Gauss rule's nodes; not with --quadrature lattice");
  }
  if (derivative < 0 || derivative > 2)
    throw UsageError("derivative must be 0 (none), 1 (along x) or 2 (along y)");
  if (derivative != 0 && plan.settings.quadrature != Quadrature::gauss)
    throw UsageError("an image's derivative is the Gauss rule's; not with --quadrature lattice");
  impl_ = std::make_unique<Impl>(Impl{std::move(plan), std::move(views), std::move(opt),
                                      std::move(offsets), std::move(ctfs), derivative});
}

Projector::~Projector() = default;
Projector::Projector(Projector&&) noexcept = default;
Projector& Projector::operator=(Projector&&) noexcept = default;

std::size_t Projector::volume_size() const {
  return static_cast<std::size_t>(impl_->plan.geometry.voxel_count());
}
std::size_t Projector::stack_size() const {
  return impl_->offsets.back();
}
std::size_t Projector::offset(std::size_t view) const {
  return impl_->offsets.at(view);
}
const VolumeGeometry& Projector::geometry() const {
  return impl_->plan.geometry;
}
const std::vector<View>& Projector::views() const {
  return impl_->views;
}
const Settings& Projector::settings() const {
  return impl_->plan.settings;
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
  const detail::TransformPlan& plan = p.plan;
  require_memory(Spectrum::estimate_bytes(plan.geometry.size, plan.settings), plan.memory_limit,
                 "the " + to_string(plan.settings.precision) + " spectrum");
  const auto grid = detail::build_spectrum_grid<T, S>(plan, volume, p.options);
  for (std::size_t i = 0; i < p.views.size(); ++i) {
    if (plan.settings.quadrature == Quadrature::gauss) {
      ProjectOptions options;
      if (!p.ctfs.empty()) options.ctf = p.ctfs[i];
      options.derivative = p.derivative;
      detail::quadrature_image(plan, *grid, p.views[i], options, stack + p.offsets[i]);
    } else
      detail::project_linear<T, S>(plan, *grid, p.views[i], stack + p.offsets[i]);
  }
}

template <typename T, typename S>
void adjoint_in(const Projector::Impl& p, const S* stack, S* volume) {
  detail::AdjointGrid<T> grid(p.plan);
  for (std::size_t i = 0; i < p.views.size(); ++i)
    grid.add_adjoint(p.views[i], stack + p.offsets[i], p.ctfs.empty() ? Ctf{} : p.ctfs[i],
                     p.derivative);
  grid.finish(volume, true);
}

template <typename S>
void forward_any(const Projector::Impl& p, const S* volume, S* stack) {
  check_finite(volume, static_cast<std::size_t>(p.plan.geometry.voxel_count()), "volume");
  if (p.plan.single())
    forward_in<float>(p, volume, stack);
  else
    forward_in<double>(p, volume, stack);
}

template <typename S>
void adjoint_any(const Projector::Impl& p, const S* stack, S* volume) {
  check_finite(stack, p.offsets.back(), "stack");
  if (p.plan.single())
    adjoint_in<float>(p, stack, volume);
  else
    adjoint_in<double>(p, stack, volume);
}

}  // namespace

namespace {

template <typename S>
void check_sizes(const Projector& A, std::span<const S> in, std::span<S> out, bool adjoint) {
  const std::size_t volume = A.volume_size(), stack = A.stack_size();
  const std::size_t want_in = adjoint ? stack : volume, want_out = adjoint ? volume : stack;
  const char* what = adjoint ? "adjoint" : "forward";
  if (in.size() != want_in || out.size() != want_out)
    throw UsageError(std::string("Projector::") + what + ": " + std::to_string(in.size()) +
                     " values in and " + std::to_string(out.size()) + " out, for " +
                     std::to_string(want_in) + " and " + std::to_string(want_out));
}

}  // namespace

void Projector::forward(std::span<const double> volume, std::span<double> stack) const {
  check_sizes(*this, volume, stack, false);
  forward_any(*impl_, volume.data(), stack.data());
}
void Projector::forward(std::span<const float> volume, std::span<float> stack) const {
  check_sizes(*this, volume, stack, false);
  forward_any(*impl_, volume.data(), stack.data());
}
void Projector::adjoint(std::span<const double> stack, std::span<double> volume) const {
  check_sizes(*this, stack, volume, true);
  adjoint_any(*impl_, stack.data(), volume.data());
}
void Projector::adjoint(std::span<const float> stack, std::span<float> volume) const {
  check_sizes(*this, stack, volume, true);
  adjoint_any(*impl_, stack.data(), volume.data());
}

}  // namespace fvr
