// PoseProjection: each view's image from its Gauss rule, the spectrum's gradient gathered with
// the values, and the pose gradient from the image transform's adjoint (docs/math.md, "Pose
// derivatives").
#include "fvr/pose.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <mutex>
#include <numbers>
#include <string>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/threads.h"
#include "resample/gather.h"
#include "resample/taps.h"
#include "resample/width_dispatch.h"
#include "view/quadrature/gauss_legendre.h"
#include "view/quadrature/image_transform.h"
#include "view/quadrature/quadrature_view.h"
#include "view/quadrature/slice_region.h"
#include "view/slice_geometry.h"
#include "view/slice_options.h"
#include "view/spectrum_access.h"

namespace fvr {

namespace detail {
namespace {

// What one view keeps for its gradient: its points' frequencies in cycles per pixel (the rule's
// nodes, then points on the region's edges that a rotation moves), at each point the complex
// vector q whose real inner product with conj(d) is the point's share of the rotation
// gradient (d the image transform's adjoint of the loss's gradient there), and the nodes'
// values c (the shift's shares).
template <typename T>
struct PosePoints {
  std::vector<double> t1, t2;
  std::vector<std::array<std::complex<T>, 3>> q;
  std::vector<std::complex<T>> value;
};

constexpr double kTwoPi = 2 * std::numbers::pi;

// The points of projections released, for the next ones to reuse: an optimiser makes one
// projection per step, and fresh pages for each cost more than its gather. A few views' worth
// are kept, none over 64 MiB.
template <typename T>
class PointsPool {
 public:
  PosePoints<T> take() {
    std::lock_guard lock(mutex_);
    if (kept_.empty()) return {};
    PosePoints<T> p = std::move(kept_.back());
    kept_.pop_back();
    return p;
  }
  void give(PosePoints<T>&& p) {
    const std::size_t bytes = p.t1.capacity() * 2 * sizeof(double) +
                              p.q.capacity() * sizeof(p.q[0]) +
                              p.value.capacity() * sizeof(p.value[0]);
    std::lock_guard lock(mutex_);
    if (kept_.size() < 8 && bytes <= (64u << 20)) kept_.push_back(std::move(p));
  }

 private:
  std::mutex mutex_;
  std::vector<PosePoints<T>> kept_;
};

template <typename T>
PointsPool<T>& points_pool() {
  static auto* pool = new PointsPool<T>;
  return *pool;
}

template <typename T>
using GradientFn = void (*)(const SpectrumGrid<T>&, const TapTables<T>&, const Vec3*, std::size_t,
                            std::size_t, std::complex<T>*, std::array<std::complex<T>, 3>*);

// The spectrum and its gradient in grid units at nodes [j0, j1) of either sign of kappa_x (the
// mirrored half's value is the conjugate, its gradient the negated conjugate): value[j] and
// grad[j - j0].
template <int W, typename T>
FVR_TARGET_CLONES void gather_gradients(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                        const Vec3* kappa, std::size_t j0, std::size_t j1,
                                        std::complex<T>* value,
                                        std::array<std::complex<T>, 3>* grad) {
  constexpr std::size_t kAhead = 8;
  for (std::size_t j = j0; j < j1; ++j) {
    if (j + kAhead < j1) prefetch_taps(G, taps_width<W>(taps), kappa[j + kAhead]);
    const bool mirrored = kappa[j].x < 0;
    std::complex<T> g[3];
    std::complex<T> v = gather_gradient<W>(G, taps, mirrored ? -kappa[j] : kappa[j], g);
    if (mirrored) {
      v = std::conj(v);
      for (auto& c : g) c = -std::conj(c);
    }
    value[j] = v;
    grad[j - j0] = {g[0], g[1], g[2]};
  }
}

// a x b for a real a and a complex b.
template <typename T>
std::array<std::complex<T>, 3> cross(Vec3 a, const std::array<std::complex<double>, 3>& b) {
  return {std::complex<T>(a.y * b[2] - a.z * b[1]), std::complex<T>(a.z * b[0] - a.x * b[2]),
          std::complex<T>(a.x * b[1] - a.y * b[0])};
}

// The points on the region's edges that lie on a Nyquist face of the volume: as the view
// turns, those edges move, and the integral gains the integrand times their normal speed.
// For the face sigma kappa_a = 1/2 (phi = sigma kappa_a - 1/2 <= 0 inside) a rotation omega
// moves its edge outwards by -sigma b_a . (omega x eta) / |grad_k kappa_a|, b_a the index
// frequency's row (kappa_a = b_a . eta): each point's q is -sigma h (eta x b_a) / |grad_k
// kappa_a| ds, h the integrand's density. An edge that is the image band's edge too moves
// only one way (the band stays); it takes half, the mean of the two one-sided derivatives.
struct EdgePoints {
  std::vector<double> k1, k2, ds;
  std::vector<Vec3> edge;  // -sigma b_a / |grad_k kappa_a| (halved on the band's edges)
  std::size_t size() const { return k1.size(); }
};

EdgePoints edge_points(const VolumeGeometry& geom, const View& view, const ProjectOptions& options,
                       const SliceRegion& region, double eps) {
  const Vec3 u = index_frequency(geom, view.right), v = index_frequency(geom, -view.up);
  const double h = view_band(view, options), tol = 1e-9;
  EdgePoints e;
  const std::size_t nv = region.vertices.size();
  for (std::size_t i = 0; i < nv; ++i) {
    const Point2 p = region.vertices[i], q = region.vertices[(i + 1) % nv];
    const double length = std::hypot(q.k1 - p.k1, q.k2 - p.k2);
    if (!(length > 1e-12 * h)) continue;
    const auto band_side = [&](double a, double b) {
      return std::abs(a - b) < tol * h && std::abs(std::abs(a) - h) < tol * h;
    };
    const bool band_edge = band_side(p.k1, q.k1) || band_side(p.k2, q.k2);
    for (int a = 0; a < 3; ++a)
      for (const double sigma : {1.0, -1.0}) {
        const auto on = [&](Point2 r) {
          return std::abs(sigma * (u[a] * r.k1 + v[a] * r.k2) - 0.5) < tol;
        };
        if (!on(p) || !on(q)) continue;
        const Vec3 b = geom.spacing[a] * geom.direction.column(a);
        const Vec3 scaled = (-sigma * (band_edge ? 0.5 : 1.0) / std::hypot(u[a], v[a])) * b;
        // Gauss-Legendre along the edge for the integrand's frequencies along it
        const double d1 = (q.k1 - p.k1) / length, d2 = (q.k2 - p.k2) / length;
        const double freq = std::abs(d1) * region.band1 + std::abs(d2) * region.band2;
        const GaussLegendre& rule =
            gauss_legendre(gauss_count(std::numbers::pi * freq * length, eps));
        for (std::size_t j = 0; j < rule.nodes.size(); ++j) {
          const double s = 0.5 * length * rule.nodes[j];
          e.k1.push_back(0.5 * (p.k1 + q.k1) + s * d1);
          e.k2.push_back(0.5 * (p.k2 + q.k2) + s * d2);
          e.ds.push_back(0.5 * length * rule.weights[j]);
          e.edge.push_back(scaled);
        }
      }
  }
  return e;
}

// The edge points' frequencies and q into `out` from index `first` on.
template <typename T>
void fill_edge_points(const TransformPlan& plan, const SpectrumGrid<T>& G, const TapTables<T>& taps,
                      GradientFn<T> gather, const View& view, const ProjectOptions& options,
                      const EdgePoints& e, std::size_t first, PosePoints<T>& out) {
  const VolumeGeometry& geom = plan.geometry;
  const std::size_t m = e.size();
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 u = index_frequency(geom, e1), v = index_frequency(geom, e2);
  std::vector<std::complex<double>> factor(m);
  node_factors(geom, G.centre, view, options, e.k1.data(), e.k2.data(), e.ds.data(), m,
               factor.data());
  std::vector<Vec3> kappa(m);
  for (std::size_t j = 0; j < m; ++j) kappa[j] = e.k1[j] * u + e.k2[j] * v;
  std::vector<std::complex<T>> value(m);
  std::vector<std::array<std::complex<T>, 3>> unused(m);
  gather(G, taps, kappa.data(), 0, m, value.data(), unused.data());
  for (std::size_t j = 0; j < m; ++j) {
    const std::complex<double> density = factor[j] * std::complex<double>(value[j]);
    const Vec3 c = fvr::cross(e.k1[j] * e1 + e.k2[j] * e2, e.edge[j]);
    out.t1[first + j] = e.k1[j] * view.pixel_spacing;
    out.t2[first + j] = e.k2[j] * view.pixel_spacing;
    out.q[first + j] = {std::complex<T>(density * c.x), std::complex<T>(density * c.y),
                        std::complex<T>(density * c.z)};
  }
}

void check_pose_request(const ProjectOptions& options) {
  if (options.level > 0) throw UsageError("pose derivatives are of the full image: no level");
  if (options.energy_threshold > 0)
    throw UsageError("pose derivatives are of the exact image: no energy thresholding");
  if (options.lighting.active())
    throw UsageError("pose derivatives are of line integrals: no depth cueing or shading");
  if (options.ctf.enabled && options.ctf.phase_flipped)
    throw UsageError("pose derivatives are not of phase-flipped images");
  if (options.derivative != 0) throw UsageError("pose derivatives are of the image itself");
}

// One view's image into `pixels` and its points into `out`.
template <typename T>
void pose_view(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view, Vec3 pivot,
               const ProjectOptions& options, double* pixels, PosePoints<T>& out) {
  check_request(view, options);
  check_pose_request(options);
  const VolumeGeometry& geom = plan.geometry;
  const int threads = plan.threads;
  const QuadratureBudget budget = quadrature_budget<T>(plan);
  // What is kept per node (t, q, the value)
  const double per_node = 2 * sizeof(double) + 4 * sizeof(std::complex<T>);
  // The nodes kept by each thread that projects, as quadrature_image's (named by reference: a
  // lambda run by another thread would find that thread's own)
  thread_local ViewNodes kept_nodes;
  ViewNodes& nodes = kept_nodes;
  view_nodes(geom, G.centre, view, options, budget, per_node,
             ImageTransform<T>::bytes(view.width, view.height, budget.image, threads),
             plan.limit(options.memory_limit), threads, nodes);
  const std::size_t n = nodes.size();
  const TapTables<T> taps(plan.kernel);
  const GradientFn<T> gather = dispatch_resampler_width(
      plan.kernel.width(),
      [](auto w) -> GradientFn<T> { return &gather_gradients<decltype(w)::value, T>; });
  // d/d eta of the spectrum in grid units u_a = M_a kappa_a: D diag(spacing) diag(M) d/du
  const Mat3& D = geom.direction;
  const Vec3 scale{geom.spacing.x * G.padded[0], geom.spacing.y * G.padded[1],
                   geom.spacing.z * G.padded[2]};
  // The phase that puts the origin at the pivot, which a rotation about it leaves in place
  const Vec3 rp = pivot - centre_world(geom, G.centre);
  const Vec3 e1 = view.right, e2 = -view.up;
  const EdgePoints edges = edge_points(geom, view, options, nodes.region, budget.rule);
  out.value.resize(n);
  out.q.resize(n + edges.size());
  std::vector<std::complex<T>>& value = out.value;
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    // (in chunks, so that the gradients gathered stay in cache)
    constexpr std::int64_t kChunk = 256;
    std::array<std::complex<T>, 3> grad[kChunk];
    for (std::int64_t c0 = j0; c0 < j1; c0 += kChunk) {
      const std::int64_t c1 = std::min(j1, c0 + kChunk);
      gather(G, taps, nodes.kappa.data(), static_cast<std::size_t>(c0),
             static_cast<std::size_t>(c1), value.data(), grad);
      for (std::int64_t j = c0; j < c1; ++j) {
        const std::array<std::complex<T>, 3>& g = grad[j - c0];
        const std::complex<double> f = nodes.factor[j], v(value[j]);
        const Vec3 re =
            D * Vec3{scale.x * g[0].real(), scale.y * g[1].real(), scale.z * g[2].real()};
        const Vec3 im =
            D * Vec3{scale.x * g[0].imag(), scale.y * g[1].imag(), scale.z * g[2].imag()};
        std::array<std::complex<double>, 3> fh;
        for (int a = 0; a < 3; ++a)
          fh[a] = f * (std::complex<double>(re[a], im[a]) +
                       std::complex<double>(0, kTwoPi * rp[a]) * v);
        out.q[j] = cross<T>(nodes.rule.k1[j] * e1 + nodes.rule.k2[j] * e2, fh);
        value[j] = std::complex<T>(f * v);
      }
    }
  });
  image_from_values(nodes, view, budget, value.data(), threads, pixels);
  out.t1.resize(n + edges.size());
  out.t2.resize(n + edges.size());
  std::copy(nodes.t1.begin(), nodes.t1.end(), out.t1.begin());
  std::copy(nodes.t2.begin(), nodes.t2.end(), out.t2.begin());
  fill_edge_points(plan, G, taps, gather, view, options, edges, n, out);
  trim_kept(nodes, 0);
}

}  // namespace
}  // namespace detail

struct PoseProjection::Impl {
  ~Impl() {
    for (auto& p : single_points) detail::points_pool<float>().give(std::move(p));
    for (auto& p : double_points) detail::points_pool<double>().give(std::move(p));
  }
  detail::TransformPlan plan;
  bool single = false;
  std::vector<View> views;
  std::vector<std::size_t> offsets;
  std::vector<double> stack;
  std::vector<detail::PosePoints<float>> single_points;
  std::vector<detail::PosePoints<double>> double_points;
};

PoseProjection::PoseProjection(const Spectrum& spectrum, std::vector<View> views,
                               std::vector<Vec3> pivots, const ProjectOptions& options,
                               std::vector<Ctf> ctfs) {
  const detail::TransformPlan& plan = detail::spectrum_plan(spectrum);
  if (plan.settings.quadrature != Quadrature::gauss)
    throw UsageError("pose derivatives are the Gauss rule's: not with the lattice");
  const auto* single = detail::fourier_grid<float>(spectrum);
  const auto* dbl = detail::fourier_grid<double>(spectrum);
  if (!single && !dbl) throw UsageError("pose derivatives need a Fourier spectrum, not Hartley's");
  if (pivots.size() != views.size())
    throw UsageError("one pivot per view: " + std::to_string(pivots.size()) + " for " +
                     std::to_string(views.size()) + " views");
  if (!ctfs.empty() && ctfs.size() != views.size())
    throw UsageError("one CTF per view or none: " + std::to_string(ctfs.size()) + " for " +
                     std::to_string(views.size()) + " views");
  impl_ = std::make_unique<Impl>(Impl{plan, single != nullptr, {}, {}, {}, {}, {}});
  Impl& s = *impl_;
  s.offsets.push_back(0);
  for (const View& v : views) {
    detail::check_request(v, options);
    s.offsets.push_back(s.offsets.back() + static_cast<std::size_t>(v.width) * v.height);
  }
  require_memory(static_cast<double>(s.offsets.back()) * sizeof(double),
                 plan.limit(options.memory_limit), "the pose projections' images");
  s.stack.assign(s.offsets.back(), 0.0);
  for (std::size_t i = 0; i < views.size(); ++i)
    if (single)
      s.single_points.push_back(detail::points_pool<float>().take());
    else
      s.double_points.push_back(detail::points_pool<double>().take());
  for (std::size_t i = 0; i < views.size(); ++i) {
    ProjectOptions o = options;
    if (!ctfs.empty()) o.ctf = ctfs[i];
    double* pixels = s.stack.data() + s.offsets[i];
    if (single)
      detail::pose_view(plan, *single, views[i], pivots[i], o, pixels, s.single_points[i]);
    else
      detail::pose_view(plan, *dbl, views[i], pivots[i], o, pixels, s.double_points[i]);
  }
  s.views = std::move(views);
}

PoseProjection::~PoseProjection() = default;
PoseProjection::PoseProjection(PoseProjection&&) noexcept = default;
PoseProjection& PoseProjection::operator=(PoseProjection&&) noexcept = default;

std::size_t PoseProjection::size() const {
  return impl_->views.size();
}
std::size_t PoseProjection::offset(std::size_t view) const {
  return impl_->offsets.at(view);
}
const std::vector<double>& PoseProjection::stack() const {
  return impl_->stack;
}

std::size_t PoseProjection::bytes() const {
  std::size_t b = impl_->stack.size() * sizeof(double);
  const auto add = [&b](const auto& points) {
    for (const auto& p : points)
      b += p.t1.size() * 2 * sizeof(double) + p.q.size() * sizeof(p.q[0]) +
           p.value.size() * sizeof(p.value[0]);
  };
  add(impl_->single_points);
  add(impl_->double_points);
  return b;
}

namespace {

template <typename T>
PoseGradient view_gradient(const detail::TransformPlan& plan, const View& view,
                           const detail::PosePoints<T>& p, const double* grad) {
  const std::size_t m = p.t1.size();
  std::vector<std::complex<T>> d(m);
  detail::image_adjoint(view, detail::quadrature_budget<T>(plan), grad, p.t1.data(), p.t2.data(), m,
                        plan.threads, d.data());
  PoseGradient g;
  double rot[3] = {0, 0, 0}, shift[2] = {0, 0};
  for (std::size_t j = 0; j < m; ++j) {
    const double dr = d[j].real(), di = d[j].imag();
    for (int a = 0; a < 3; ++a) rot[a] += dr * p.q[j][a].real() + di * p.q[j][a].imag();
  }
  // The content moved by s: each node's value times exp(-2 pi i k . s)
  const double to_k = detail::kTwoPi / view.pixel_spacing;
  for (std::size_t j = 0; j < p.value.size(); ++j) {
    // Re(conj(d) c (-i a)) = a Im(conj(d) c)
    const double im = static_cast<double>(d[j].real()) * p.value[j].imag() -
                      static_cast<double>(d[j].imag()) * p.value[j].real();
    shift[0] += to_k * p.t1[j] * im;
    shift[1] += to_k * p.t2[j] * im;
  }
  g.rotation = {rot[0], rot[1], rot[2]};
  g.shift = {shift[0], shift[1]};
  return g;
}

}  // namespace

std::vector<PoseGradient> PoseProjection::gradient(std::span<const double> grad) const {
  const Impl& s = *impl_;
  if (grad.size() != s.stack.size())
    throw UsageError("the loss's gradient has " + std::to_string(grad.size()) +
                     " values for a stack of " + std::to_string(s.stack.size()));
  std::vector<PoseGradient> out(s.views.size());
  for (std::size_t i = 0; i < s.views.size(); ++i) {
    const double* g = grad.data() + s.offsets[i];
    out[i] = s.single ? view_gradient<float>(s.plan, s.views[i], s.single_points[i], g)
                      : view_gradient<double>(s.plan, s.views[i], s.double_points[i], g);
  }
  return out;
}

}  // namespace fvr
