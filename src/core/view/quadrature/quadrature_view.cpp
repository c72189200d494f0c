#include "view/quadrature/quadrature_view.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/memory.h"
#include "fvr/threads.h"
#include "resample/gather.h"
#include "resample/taps.h"
#include "resample/width_dispatch.h"
#include "util/bounded_cache.h"
#include "util/instantiate.h"
#include "view/quadrature/image_transform.h"
#include "view/quadrature/node_phases.h"
#include "view/quadrature/slice_region.h"
#include "view/quadrature/slice_rule.h"
#include "view/slice_geometry.h"
#include "view/slice_lighting.h"
#include "view/slice_options.h"
#include "view/view_slice.h"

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

// What the gather of a view's nodes reads besides the spectrum.
struct NodeQuery {
  const Vec3* kappa;
  const double *k1, *k2;       // world frequency (the shading's gradient term)
  const unsigned char* skip;   // energy thresholding: nodes left zero; null: none
  const SliceLighting* light;  // depth cueing and shading; null: none
};

template <typename T>
using NodeFn = void (*)(const SpectrumGrid<T>&, const TapTables<T>&, const NodeQuery&, std::size_t,
                        std::size_t, std::complex<T>*);

// The spectrum at nodes [j0, j1) of index frequency kappa (either sign of kappa_x: the mirrored
// half is the conjugate of the stored one, its derivative the negated conjugate), lit where
// asked: the same combination of value and derivative as the lattice's samples.
template <int W, typename T, bool Lit>
FVR_TARGET_CLONES void gather_nodes(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                    const NodeQuery& q, std::size_t j0, std::size_t j1,
                                    std::complex<T>* out) {
  // The hardware does not follow a gather's w x w short rows: its rows asked for a few nodes
  // ahead (a row's nodes are neighbours in the spectrum)
  constexpr std::size_t kAhead = 8;
  for (std::size_t j = j0; j < j1; ++j) {
    if (j + kAhead < j1) prefetch_taps(G, taps_width<W>(taps), q.kappa[j + kAhead]);
    if (q.skip && q.skip[j]) {
      out[j] = 0;
      continue;
    }
    const bool mirrored = q.kappa[j].x < 0;
    const Vec3 kappa = mirrored ? -q.kappa[j] : q.kappa[j];
    if constexpr (Lit) {
      std::complex<T> dv = 0;
      std::complex<T> v = q.light->cued ? interpolate_dw<W>(G, taps, kappa, q.light->delta, dv)
                                        : interpolate_w<W>(G, taps, kappa);
      if (mirrored) {
        v = std::conj(v);
        dv = -std::conj(dv);
      }
      out[j] = q.light->combine(v, dv, q.k1[j], q.k2[j]);
    } else {
      const std::complex<T> v = interpolate_w<W>(G, taps, kappa);
      out[j] = mirrored ? std::conj(v) : v;
    }
  }
}

// The image transform of a size and tolerance, planned once per process (the few most recent).
template <typename T>
std::shared_ptr<const ImageTransform<T>> image_transform(int width, int height, double eps) {
  static auto* transforms = new BoundedCache<std::tuple<int, int, double>, ImageTransform<T>>(16);
  return transforms->get({width, height, eps}, [&] {
    return std::make_shared<const ImageTransform<T>>(width, height, eps);
  });
}

}  // namespace

void view_nodes(const VolumeGeometry& geom, const std::array<long, 3>& centre, const View& view,
                const ProjectOptions& options, const QuadratureBudget& budget,
                double bytes_per_node, double transform_bytes, std::size_t memory_limit,
                int threads, ViewNodes& nodes) {
  check_request(view, options);
  const double ps = view.pixel_spacing;
  const bool level = options.level > 0;
  const double band = view_band(view, options);
  SliceRegion region = slice_region(geom, view, band);
  // What the options' weights add to the integrand's bandwidths: the taper's cosine,
  // cos(pi (k / band - 0.6) / 0.4), and the filter's Gaussians, whose spatial kernels reach
  // sqrt(ln 2 ln(1 / eps)) / (pi F) before they fall below eps
  double extra = level ? 1.25 / band : 0;
  const FrequencyFilter& f = options.filter;
  if (f.active()) {
    const double cut = f.kind == FrequencyFilter::Kind::bandpass ? std::min(f.f1, f.f2) : f.f1;
    extra += std::sqrt(std::log(2.0) * std::log(1 / budget.rule)) / (std::numbers::pi * cut);
  }
  // and the CTF's point spread, out to the band's corner
  if (options.ctf.enabled) extra += options.ctf.reach(std::sqrt(2.0) * band);
  region.band1 += extra;
  region.band2 += extra;
  nodes.region = region;
  // A level's taper bends at 0.6 of the band: pieces on which the integrand is smooth
  std::vector<SliceRegion> pieces{region};
  if (level) {
    const double c = 0.6 * band;
    std::vector<SliceRegion> split;
    for (const SliceRegion& a : {clip_region(region, 1, 0, c), clip_region(region, -1, 0, -c)}) {
      const SliceRegion middle = clip_region(clip_region(a, 0, 1, c), 0, -1, c);
      for (const SliceRegion& q : {clip_region(a, 0, 1, -c), middle, clip_region(a, 0, -1, -c)})
        if (!q.vertices.empty()) split.push_back(q);
    }
    pieces = std::move(split);
  }

  // What the rule costs at most, before anything is computed or allocated
  double bound = 0;
  for (const SliceRegion& r : pieces) bound += slice_rule_bound(r, budget.rule);
  const double node_bytes = 5.0 * sizeof(double) + sizeof(Vec3) + 3 * sizeof(double) +
                            sizeof(std::complex<double>) + bytes_per_node;
  const double image_bytes = static_cast<double>(view.width) * view.height * sizeof(double);
  require_memory(bound * node_bytes + transform_bytes + image_bytes, memory_limit,
                 "the quadrature of this " + std::to_string(view.width) + "x" +
                     std::to_string(view.height) + " view (up to " +
                     std::to_string(static_cast<long long>(bound)) + " nodes)");
  SliceRule& rule = nodes.rule;
  rule.k1.clear();
  rule.k2.clear();
  rule.weight.clear();
  for (const SliceRegion& r : pieces) append_slice_rule(r, budget.rule, rule);
  const std::size_t n = rule.size();

  const Vec3 u = index_frequency(geom, view.right), v = index_frequency(geom, -view.up);
  nodes.kappa.resize(n);
  nodes.t1.resize(n);
  nodes.t2.resize(n);
  nodes.factor.resize(n);
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    for (std::int64_t j = j0; j < j1; ++j) {
      const double k1 = rule.k1[j], k2 = rule.k2[j];
      nodes.kappa[j] = k1 * u + k2 * v;
      nodes.t1[j] = k1 * ps;
      nodes.t2[j] = k2 * ps;
    }
    node_factors(geom, centre, view, options, rule.k1.data() + j0, rule.k2.data() + j0,
                 rule.weight.data() + j0, static_cast<std::size_t>(j1 - j0),
                 nodes.factor.data() + j0);
  });
}

double view_band(const View& view, const ProjectOptions& options) {
  const double ps = view.pixel_spacing;
  return options.level > 0 ? 1.0 / (2 * ps * std::ldexp(1.0, options.level)) : 0.5 / ps;
}

void node_factors(const VolumeGeometry& geom, const std::array<long, 3>& centre, const View& view,
                  const ProjectOptions& options, const double* k1, const double* k2,
                  const double* weight, std::size_t n, std::complex<double>* factor) {
  const bool level = options.level > 0;
  const double band = view_band(view, options);
  const Vec3 r = view.pixel_center(view.width / 2, view.height / 2) - centre_world(geom, centre);
  const double volume = voxel_volume(geom), r1 = dot(view.right, r), r2 = -dot(view.up, r);
  const FrequencyFilter& f = options.filter;
  const std::optional<Ctf::Terms> ctf =
      options.ctf.enabled ? std::optional(options.ctf.terms()) : std::nullopt;
  for (std::size_t j = 0; j < n; ++j) {
    double w = weight[j] * volume;
    if (level) w *= level_taper(k1[j] / band) * level_taper(k2[j] / band);
    if (f.active()) w *= f.response(std::hypot(k1[j], k2[j]));
    if (ctf) w *= ctf->value(k1[j], k2[j]);
    factor[j] = w;
  }
  apply_node_phases(k1, k2, r1, r2, n, factor);
  // The derivative along e1 or e2 of sum_j factor_j exp(2 pi i (k1 t1 + k2 t2))
  if (options.derivative != 0)
    for (std::size_t j = 0; j < n; ++j)
      factor[j] *=
          std::complex<double>(0, 2 * std::numbers::pi * (options.derivative == 1 ? k1[j] : k2[j]));
}

namespace {

// The spectrum gathered at the nodes, lit where asked, times their factors; energy
// thresholding's skipped nodes left zero.
template <typename T>
SkippedNodes gather_values(const SpectrumGrid<T>& G, const Kernel& kernel,
                           const VolumeGeometry& geom, const View& view,
                           const ProjectOptions& options, const ViewNodes& nodes, int threads,
                           std::complex<T>* c) {
  const std::size_t n = nodes.size();
  // Energy thresholding: the nodes in the bricks skipped, and the most they could have held
  std::vector<unsigned char> skip;
  SkippedNodes skipped;
  if (options.energy_threshold > 0) {
    const EnergyMap& map = G.energy_map();
    const float level = map.level(options.energy_threshold);
    const double l1_cubed = std::pow(kernel_l1(kernel), 3);
    skip.assign(n, 0);
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 k = nodes.kappa[j].x < 0 ? -nodes.kappa[j] : nodes.kappa[j];
      const long brick = map.brick_at(k, G.padded);
      if (map.energy[brick] <= level) {
        skip[j] = 1;
        ++skipped.count;
        skipped.bound += 2 * std::abs(nodes.factor[j]) * l1_cubed * map.bound[brick];
      }
    }
  }
  SliceLighting light;
  if (options.lighting.active())
    light = slice_lighting(options.lighting, geom, G.centre, G.padded, view, 1, 1);
  const NodeQuery query{nodes.kappa.data(), nodes.rule.k1.data(), nodes.rule.k2.data(),
                        skip.empty() ? nullptr : skip.data(), light.active ? &light : nullptr};
  const TapTables<T> taps(kernel);
  const bool lit = light.active;
  const NodeFn<T> gather = dispatch_resampler_width(kernel.width(), [lit](auto w) -> NodeFn<T> {
    constexpr int W = decltype(w)::value;
    return lit ? &gather_nodes<W, T, true> : &gather_nodes<W, T, false>;
  });
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    gather(G, taps, query, static_cast<std::size_t>(j0), static_cast<std::size_t>(j1), c);
    for (std::int64_t j = j0; j < j1; ++j) c[j] *= std::complex<T>(nodes.factor[j]);
  });
  return skipped;
}

// The Hartley grid's values at the nodes (as the Fourier grid's), times their factors.
template <typename T>
SkippedNodes gather_values(const HartleyGrid<T>& G, const Kernel& kernel, const VolumeGeometry&,
                           const View&, const ProjectOptions&, const ViewNodes& nodes, int threads,
                           std::complex<T>* c) {
  const std::size_t n = nodes.size();
  hartley_nodes(G, kernel, nodes.kappa.data(), n, threads, c);
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    for (std::int64_t j = j0; j < j1; ++j) c[j] *= std::complex<T>(nodes.factor[j]);
  });
  return {};
}

}  // namespace

template <template <typename> class Grid, typename T>
SkippedNodes view_values(const TransformPlan& plan, const Grid<T>& G, const View& view,
                         const ProjectOptions& options, std::size_t memory_limit, ViewNodes& nodes,
                         std::vector<std::complex<T>>& values) {
  const Kernel& kernel = plan.kernel;
  const int threads = plan.threads;
  const QuadratureBudget budget = quadrature_budget<T>(plan);
  if constexpr (std::is_same_v<Grid<T>, HartleyGrid<T>>) {
    if (options.energy_threshold > 0)
      throw UsageError("energy thresholding is available on the Fourier path only");
    if (options.lighting.active())
      throw UsageError("depth cueing and shading are available on the Fourier path only");
  }
  if (options.lighting.cued() && kernel.degree() == 0)
    throw UsageError("depth cueing needs the kernel's derivative: not with the nearest kernel");
  view_nodes(plan.geometry, G.centre, view, options, budget, sizeof(std::complex<T>) + 1,
             ImageTransform<T>::bytes(view.width, view.height, budget.image, threads),
             options.memory_limit ? options.memory_limit : memory_limit, threads, nodes);
  values.resize(nodes.size());
  return gather_values(G, kernel, plan.geometry, view, options, nodes, threads, values.data());
}

template <typename T, typename P>
void image_from_values(const ViewNodes& nodes, const View& view, const QuadratureBudget& budget,
                       const std::complex<T>* values, int threads, P* pixels) {
  image_transform<T>(view.width, view.height, budget.image)
      ->forward(nodes.t1.data(), nodes.t2.data(), values, nodes.size(), pixels, threads);
}

bool trim_kept(ViewNodes& nodes, std::size_t value_bytes) {
  if (nodes.size() * (sizeof(Vec3) + 5 * sizeof(double) + value_bytes + 16) <= (64u << 20))
    return false;
  nodes = ViewNodes{};
  return true;
}

template <template <typename> class Grid, typename T, typename P>
void quadrature_image(const TransformPlan& plan, const Grid<T>& G, const View& view,
                      const ProjectOptions& options, P* pixels, ProjectStats* stats) {
  const QuadratureBudget budget = quadrature_budget<T>(plan);
  // The nodes and their values kept by each thread that renders (their pages, fresh for every
  // view, cost more than filling them); named by reference, since a lambda run by another
  // thread would find that thread's own
  thread_local ViewNodes kept_nodes;
  thread_local std::vector<std::complex<T>> kept_values;
  ViewNodes& nodes = kept_nodes;
  std::vector<std::complex<T>>& c = kept_values;
  const SkippedNodes skipped = view_values(plan, G, view, options, plan.memory_limit, nodes, c);
  const std::size_t n = nodes.size();
  image_from_values(nodes, view, budget, c.data(), plan.threads, pixels);
  if (options.ctf.enabled && options.ctf.phase_flipped)
    phase_flip(options.ctf, view.width, view.height, view.pixel_spacing, pixels);
  if (trim_kept(nodes, sizeof(std::complex<T>))) c = std::vector<std::complex<T>>{};
  if (stats) {
    *stats = ProjectStats{};
    stats->nodes = n;
    if (options.energy_threshold > 0) {
      double peak = 0;
      for (std::size_t i = 0; i < static_cast<std::size_t>(view.width) * view.height; ++i)
        peak = std::max(peak, std::abs(static_cast<double>(pixels[i])));
      stats->skipped_fraction = n > 0 ? static_cast<double>(skipped.count) / n : 0;
      stats->error_bound = peak > 0 ? skipped.bound / peak : (skipped.bound > 0 ? INFINITY : 0);
    }
  }
}

template <typename T, typename P>
void image_adjoint(const View& view, const QuadratureBudget& budget, const P* pixels,
                   const double* t1, const double* t2, std::size_t n, int threads,
                   std::complex<T>* d) {
  image_transform<T>(view.width, view.height, budget.image)->adjoint(pixels, t1, t2, n, d, threads);
}

template <typename T, typename P>
void quadrature_adjoint(const ViewNodes& nodes, const View& view, const QuadratureBudget& budget,
                        const P* pixels, int threads, std::vector<std::complex<T>>& values) {
  const std::size_t n = nodes.size();
  values.resize(n);
  image_adjoint(view, budget, pixels, nodes.t1.data(), nodes.t2.data(), n, threads, values.data());
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    for (std::int64_t j = j0; j < j1; ++j) {
      const std::complex<T> v = std::conj(std::complex<T>(nodes.factor[j])) * values[j];
      values[j] = nodes.kappa[j].x < 0 ? std::conj(v) : v;
    }
  });
}

template <template <typename> class Grid, typename T>
Image project_by_quadrature(const TransformPlan& plan, const Grid<T>& G, const View& view,
                            const ProjectOptions& options, ProjectStats* stats) {
  check_request(view, options);
  require_memory(
      static_cast<double>(view.width) * view.height * sizeof(float),
      plan.limit(options.memory_limit),
      "the " + std::to_string(view.width) + "x" + std::to_string(view.height) + " image");
  Image img(view.width, view.height, view.pixel_spacing);
  quadrature_image(plan, G, view, options, img.pixels.data(), stats);
  return img;
}

#define FVR_QUADRATURE(T, P)                                                                 \
  template void quadrature_image(const TransformPlan&, const SpectrumGrid<T>&, const View&,  \
                                 const ProjectOptions&, P*, ProjectStats*);                  \
  template void quadrature_adjoint(const ViewNodes&, const View&, const QuadratureBudget&,   \
                                   const P*, int, std::vector<std::complex<T>>&);            \
  template void image_from_values(const ViewNodes&, const View&, const QuadratureBudget&,    \
                                  const std::complex<T>*, int, P*);                          \
  template void image_adjoint(const View&, const QuadratureBudget&, const P*, const double*, \
                              const double*, std::size_t, int, std::complex<T>*);
FVR_FOR_EACH_PRECISION_AND_DATA(FVR_QUADRATURE)
#undef FVR_QUADRATURE

#define FVR_GRID(G, T)                                                                 \
  template SkippedNodes view_values(const TransformPlan&, const G<T>&, const View&,    \
                                    const ProjectOptions&, std::size_t, ViewNodes&,    \
                                    std::vector<std::complex<T>>&);                    \
  template Image project_by_quadrature(const TransformPlan&, const G<T>&, const View&, \
                                       const ProjectOptions&, ProjectStats*);
#define FVR_GRIDS(T) FVR_GRID(SpectrumGrid, T) FVR_GRID(HartleyGrid, T)
FVR_FOR_EACH_PRECISION(FVR_GRIDS)
#undef FVR_GRIDS
#undef FVR_GRID

}  // namespace fvr::detail
