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

template <typename T>
Image project_by_quadrature(const SpectrumGrid<T>& G, const Kernel& kernel,
                            const VolumeGeometry& geom, const View& view,
                            const ProjectOptions& options, double tolerance, int threads,
                            std::size_t memory_limit, ProjectStats* stats) {
  if (view.width < 1 || view.height < 1)
    throw UsageError("the view's size must be at least 1x1 pixels");
  if (options.filter.active() || options.level > 0 || options.energy_threshold > 0 ||
      options.lighting.active())
    throw UsageError(
        "the Gauss quadrature renders plain views only so far; filters, levels, energy "
        "thresholds and lighting use the lattice (--quadrature lattice)");
  threads = threads > 0 ? threads : hardware_threads();
  const QuadratureBudget budget = quadrature_budget(tolerance, sizeof(T) == 4);

  // The region, its rule and what they cost, before anything is allocated
  const SliceRegion region = slice_region(geom, view);
  const std::size_t n = slice_rule_size(region, budget.rule);
  const double node_bytes = 3.0 * sizeof(double) + sizeof(Vec3) + sizeof(std::complex<T>);
  require_memory(
      n * node_bytes + ImageTransform<T>::bytes(view.width, view.height, budget.image, threads),
      options.memory_limit ? options.memory_limit : memory_limit,
      "the quadrature of this " + std::to_string(view.width) + "x" + std::to_string(view.height) +
          " view (" + std::to_string(n) + " nodes)");
  const SliceRule rule = slice_rule(region, budget.rule);

  // The spectrum at the nodes, times weight, voxel volume and the phase that moves the
  // transform's origin from the centre voxel to the image's centre pixel
  const double ps = view.pixel_spacing;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 r = view.pixel_center(view.width / 2, view.height / 2) - centre_world(geom, G.centre);
  const double volume = voxel_volume(geom), r1 = dot(e1, r), r2 = dot(e2, r);
  std::vector<Vec3> kappa(n);
  std::vector<double> t1(n), t2(n);
  std::vector<std::complex<T>> c(n);
  const TapTables<T> taps(kernel);
  const NodeFn<T> gather = dispatch_resampler_width(
      kernel.width(), [](auto w) -> NodeFn<T> { return &gather_nodes<decltype(w)::value, T>; });
  const Vec3 u = index_frequency(geom, e1), v = index_frequency(geom, e2);
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    for (std::int64_t j = j0; j < j1; ++j) {
      kappa[j] = rule.k1[j] * u + rule.k2[j] * v;
      t1[j] = rule.k1[j] * ps;
      t2[j] = rule.k2[j] * ps;
    }
    gather(G, taps, kappa.data() + j0, static_cast<std::size_t>(j1 - j0), c.data() + j0);
    for (std::int64_t j = j0; j < j1; ++j)
      c[j] *= std::complex<T>(
          std::polar(rule.weight[j] * volume, kTwoPi * (rule.k1[j] * r1 + rule.k2[j] * r2)));
  });

  // The image from the nodes
  Image img(view.width, view.height, ps);
  image_transform<T>(view.width, view.height, budget.image)
      .forward(t1.data(), t2.data(), c.data(), n, img.pixels.data(), threads);
  if (stats) {
    *stats = ProjectStats{};
    stats->nodes = n;
  }
  return img;
}

template Image project_by_quadrature(const SpectrumGrid<float>&, const Kernel&,
                                     const VolumeGeometry&, const View&, const ProjectOptions&,
                                     double, int, std::size_t, ProjectStats*);
template Image project_by_quadrature(const SpectrumGrid<double>&, const Kernel&,
                                     const VolumeGeometry&, const View&, const ProjectOptions&,
                                     double, int, std::size_t, ProjectStats*);

}  // namespace fvr::detail
