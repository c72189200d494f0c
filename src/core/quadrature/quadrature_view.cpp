#include "quadrature/quadrature_view.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/threads.h"
#include "gather.h"
#include "quadrature/image_transform.h"
#include "quadrature/slice_region.h"
#include "quadrature/slice_rule.h"
#include "slice_geometry.h"
#include "taps.h"
#include "width_dispatch.h"

namespace fvr::detail {

QuadratureBudget quadrature_budget(double tolerance, bool single) {
  // The kernel's rows of the accuracy table take most of the tolerance; the rule is bounded a
  // priori per exponential (slice_rule.h) and the transform by its width, each a tenth. Float
  // grids round at about 1e-7 of their terms.
  QuadratureBudget b;
  b.rule = tolerance / 10;
  b.image = std::max(tolerance / 10, single ? 1e-6 : 1e-15);
  return b;
}

namespace {

template <typename T>
using NodeFn = void (*)(const SpectrumGrid<T>&, const TapTables<T>&, const Vec3*, std::size_t,
                        std::complex<T>*);

// The spectrum at nodes of index frequency kappa (either sign of kappa_x: the mirrored half is
// the conjugate of the stored one).
template <int W, typename T>
FVR_TARGET_CLONES void gather_nodes(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                    const Vec3* kappa, std::size_t n, std::complex<T>* out) {
  for (std::size_t j = 0; j < n; ++j) {
    const bool mirrored = kappa[j].x < 0;
    const std::complex<T> v = interpolate_w<W>(G, taps, mirrored ? -kappa[j] : kappa[j]);
    out[j] = mirrored ? std::conj(v) : v;
  }
}

// The image transform of a size and tolerance, planned once per process.
template <typename T>
const ImageTransform<T>& image_transform(int width, int height, double eps) {
  static std::mutex mutex;
  static std::map<std::tuple<int, int, double>, std::unique_ptr<ImageTransform<T>>> plans;
  std::lock_guard lock(mutex);
  auto& p = plans[{width, height, eps}];
  if (!p) p = std::make_unique<ImageTransform<T>>(width, height, eps);
  return *p;
}

}  // namespace

double quadrature_tolerance(const SpectrumOptions& options) {
  return options.tolerance > 0 ? options.tolerance : 1e-3;
}

ViewNodes view_nodes(const VolumeGeometry& geom, const std::array<long, 3>& centre,
                     const View& view, const QuadratureBudget& budget, double bytes_per_node,
                     double transform_bytes, std::size_t memory_limit, int threads) {
  if (view.width < 1 || view.height < 1)
    throw UsageError("the view's size must be at least 1x1 pixels");
  // The region, its rule and what they cost, before anything is allocated
  const SliceRegion region = slice_region(geom, view);
  const std::size_t n = slice_rule_size(region, budget.rule);
  const double node_bytes = 3.0 * sizeof(double) + sizeof(Vec3) + 3 * sizeof(double) +
                            sizeof(std::complex<double>) + bytes_per_node;
  require_memory(n * node_bytes + transform_bytes, memory_limit,
                 "the quadrature of this " + std::to_string(view.width) + "x" +
                     std::to_string(view.height) + " view (" + std::to_string(n) + " nodes)");
  const SliceRule rule = slice_rule(region, budget.rule);
  const double ps = view.pixel_spacing;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 r = view.pixel_center(view.width / 2, view.height / 2) - centre_world(geom, centre);
  const double volume = voxel_volume(geom), r1 = dot(e1, r), r2 = dot(e2, r);
  const Vec3 u = index_frequency(geom, e1), v = index_frequency(geom, e2);
  ViewNodes nodes;
  nodes.kappa.resize(n);
  nodes.t1.resize(n);
  nodes.t2.resize(n);
  nodes.factor.resize(n);
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    for (std::int64_t j = j0; j < j1; ++j) {
      nodes.kappa[j] = rule.k1[j] * u + rule.k2[j] * v;
      nodes.t1[j] = rule.k1[j] * ps;
      nodes.t2[j] = rule.k2[j] * ps;
      nodes.factor[j] =
          std::polar(rule.weight[j] * volume, kTwoPi * (rule.k1[j] * r1 + rule.k2[j] * r2));
    }
  });
  return nodes;
}

namespace {

void check_plain(const ProjectOptions& options) {
  if (options.filter.active() || options.level > 0 || options.energy_threshold > 0 ||
      options.lighting.active())
    throw UsageError(
        "the Gauss quadrature renders plain views only so far; filters, levels, energy "
        "thresholds and lighting use the lattice (--quadrature lattice)");
}

}  // namespace

template <typename T, typename P>
std::size_t quadrature_image(const SpectrumGrid<T>& G, const Kernel& kernel,
                             const VolumeGeometry& geom, const View& view,
                             const ProjectOptions& options, double tolerance, int threads,
                             std::size_t memory_limit, P* pixels) {
  check_plain(options);
  threads = threads > 0 ? threads : hardware_threads();
  const QuadratureBudget budget = quadrature_budget(tolerance, sizeof(T) == 4);
  const ViewNodes nodes =
      view_nodes(geom, G.centre, view, budget, sizeof(std::complex<T>),
                 ImageTransform<T>::bytes(view.width, view.height, budget.image, threads),
                 options.memory_limit ? options.memory_limit : memory_limit, threads);
  const std::size_t n = nodes.size();

  // The spectrum at the nodes, times their factors
  std::vector<std::complex<T>> c(n);
  const TapTables<T> taps(kernel);
  const NodeFn<T> gather = dispatch_resampler_width(
      kernel.width(), [](auto w) -> NodeFn<T> { return &gather_nodes<decltype(w)::value, T>; });
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    gather(G, taps, nodes.kappa.data() + j0, static_cast<std::size_t>(j1 - j0), c.data() + j0);
    for (std::int64_t j = j0; j < j1; ++j) c[j] *= std::complex<T>(nodes.factor[j]);
  });

  // The image from the nodes
  image_transform<T>(view.width, view.height, budget.image)
      .forward(nodes.t1.data(), nodes.t2.data(), c.data(), n, pixels, threads);
  return n;
}

template <typename T, typename P>
void quadrature_adjoint(const ViewNodes& nodes, const View& view, const QuadratureBudget& budget,
                        const P* pixels, int threads, std::vector<std::complex<T>>& values) {
  const std::size_t n = nodes.size();
  std::vector<std::complex<T>> d(n);
  image_transform<T>(view.width, view.height, budget.image)
      .adjoint(pixels, nodes.t1.data(), nodes.t2.data(), n, d.data(), threads);
  values.resize(n);
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    for (std::int64_t j = j0; j < j1; ++j) {
      const std::complex<T> v = std::conj(std::complex<T>(nodes.factor[j])) * d[j];
      values[j] = nodes.kappa[j].x < 0 ? std::conj(v) : v;
    }
  });
}

template <typename T>
Image project_by_quadrature(const SpectrumGrid<T>& G, const Kernel& kernel,
                            const VolumeGeometry& geom, const View& view,
                            const ProjectOptions& options, double tolerance, int threads,
                            std::size_t memory_limit, ProjectStats* stats) {
  if (view.width < 1 || view.height < 1)
    throw UsageError("the view's size must be at least 1x1 pixels");
  Image img(view.width, view.height, view.pixel_spacing);
  const std::size_t n = quadrature_image(G, kernel, geom, view, options, tolerance, threads,
                                         memory_limit, img.pixels.data());
  if (stats) {
    *stats = ProjectStats{};
    stats->nodes = n;
  }
  return img;
}

#define FVR_QUADRATURE(T, P)                                                                       \
  template std::size_t quadrature_image(const SpectrumGrid<T>&, const Kernel&,                     \
                                        const VolumeGeometry&, const View&, const ProjectOptions&, \
                                        double, int, std::size_t, P*);                             \
  template void quadrature_adjoint(const ViewNodes&, const View&, const QuadratureBudget&,         \
                                   const P*, int, std::vector<std::complex<T>>&);
FVR_QUADRATURE(float, float)
FVR_QUADRATURE(double, float)
FVR_QUADRATURE(double, double)
FVR_QUADRATURE(float, double)
#undef FVR_QUADRATURE

template Image project_by_quadrature(const SpectrumGrid<float>&, const Kernel&,
                                     const VolumeGeometry&, const View&, const ProjectOptions&,
                                     double, int, std::size_t, ProjectStats*);
template Image project_by_quadrature(const SpectrumGrid<double>&, const Kernel&,
                                     const VolumeGeometry&, const View&, const ProjectOptions&,
                                     double, int, std::size_t, ProjectStats*);

}  // namespace fvr::detail
