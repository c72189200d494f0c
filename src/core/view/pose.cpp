// PoseProjection: each view's image from its Gauss rule, the spectrum's gradient gathered with
// the values, and the pose gradient from the image transform's adjoint (docs/math.md, "Pose
// derivatives").
#include "fvr/pose.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <variant>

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

using Vec3c = std::array<std::complex<double>, 3>;

// What one view keeps for its gradient: its points' frequencies in cycles per pixel (the rule's
// nodes, then points on the region's edges that a rotation moves), at each point the complex
// vector q whose real inner product with conj(d) is the point's share of the rotation
// gradient (d the image transform's adjoint of the loss's gradient there), and the nodes'
// values c (the shift's shares).
struct PosePoints {
  std::vector<double> t1, t2;
  std::vector<Vec3c> q;
  std::vector<std::complex<double>> value;
};

constexpr double kTwoPi = 2 * std::numbers::pi;

template <typename T>
using GradientFn = void (*)(const SpectrumGrid<T>&, const TapTables<T>&, const Vec3*, std::size_t,
                            std::size_t, std::complex<T>*, std::array<std::complex<T>, 3>*);

// The spectrum and its gradient in grid units at nodes [j0, j1) of either sign of kappa_x (the
// mirrored half's value is the conjugate, its gradient the negated conjugate).
template <int W, typename T>
void gather_gradients(const SpectrumGrid<T>& G, const TapTables<T>& taps, const Vec3* kappa,
                      std::size_t j0, std::size_t j1, std::complex<T>* value,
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
    grad[j] = {g[0], g[1], g[2]};
  }
}

// a x b for a real a and a complex b.
Vec3c cross(Vec3 a, const Vec3c& b) {
  return {a.y * b[2] - a.z * b[1], a.z * b[0] - a.x * b[2], a.x * b[1] - a.y * b[0]};
}

// The points on the region's edges that lie on a Nyquist face of the volume: as the view
// turns, those edges move, and the integral gains the integrand times their normal speed.
// For the face sigma kappa_a = 1/2 (phi = sigma kappa_a - 1/2 <= 0 inside) a rotation omega
// moves its edge outwards by -sigma b_a . (omega x eta) / |grad_k kappa_a|, b_a the index
// frequency's row (kappa_a = b_a . eta): each point's q is -sigma h (eta x b_a) / |grad_k
// kappa_a| ds, h the integrand's density. An edge that is the image band's edge too moves
// only one way (the band stays); it takes half, the mean of the two one-sided derivatives.
template <typename T>
void edge_points(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view,
                 const ProjectOptions& options, const ViewNodes& nodes, double eps,
                 PosePoints& out) {
  const VolumeGeometry& geom = plan.geometry;
  const SliceRegion& region = nodes.region;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 u = index_frequency(geom, e1), v = index_frequency(geom, e2);
  const double h = view_band(view, options), ps = view.pixel_spacing;
  std::vector<double> k1, k2, ds;
  std::vector<Vec3> edge;  // -sigma b_a / |grad_k kappa_a|, per point
  const std::size_t nv = region.vertices.size();
  for (std::size_t i = 0; i < nv; ++i) {
    const Point2 p = region.vertices[i], q = region.vertices[(i + 1) % nv];
    const double length = std::hypot(q.k1 - p.k1, q.k2 - p.k2);
    if (!(length > 1e-12 * h)) continue;
    const double tol = 1e-9;
    const bool band_edge =
        (std::abs(p.k1 - q.k1) < tol * h && std::abs(std::abs(p.k1) - h) < tol * h) ||
        (std::abs(p.k2 - q.k2) < tol * h && std::abs(std::abs(p.k2) - h) < tol * h);
    for (int a = 0; a < 3; ++a)
      for (const double sigma : {1.0, -1.0}) {
        const auto on = [&](Point2 r) {
          return std::abs(sigma * (u[a] * r.k1 + v[a] * r.k2) - 0.5) < tol;
        };
        if (!on(p) || !on(q)) continue;
        const double gn = std::hypot(u[a], v[a]);
        const Vec3 b = geom.spacing[a] * geom.direction.column(a);
        const Vec3 scaled = (-sigma * (band_edge ? 0.5 : 1.0) / gn) * b;
        // Gauss-Legendre along the edge for the integrand's frequencies along it
        const double d1 = (q.k1 - p.k1) / length, d2 = (q.k2 - p.k2) / length;
        const double freq = std::abs(d1) * region.band1 + std::abs(d2) * region.band2;
        const GaussLegendre& rule =
            gauss_legendre(gauss_count(std::numbers::pi * freq * length, eps));
        for (std::size_t j = 0; j < rule.nodes.size(); ++j) {
          const double s = 0.5 * length * rule.nodes[j];
          k1.push_back(0.5 * (p.k1 + q.k1) + s * d1);
          k2.push_back(0.5 * (p.k2 + q.k2) + s * d2);
          ds.push_back(0.5 * length * rule.weights[j]);
          edge.push_back(scaled);
        }
      }
  }
  const std::size_t m = k1.size();
  std::vector<std::complex<double>> factor(m);
  node_factors(geom, G.centre, view, options, k1.data(), k2.data(), ds.data(), m, factor.data());
  for (std::size_t j = 0; j < m; ++j) {
    const Vec3 kappa = k1[j] * u + k2[j] * v;
    std::complex<double> value(interpolate(G, plan.kernel, kappa.x < 0 ? -kappa : kappa));
    if (kappa.x < 0) value = std::conj(value);
    const std::complex<double> density = factor[j] * value;
    const Vec3 eta = k1[j] * e1 + k2[j] * e2, c = fvr::cross(eta, edge[j]);
    out.t1.push_back(k1[j] * ps);
    out.t2.push_back(k2[j] * ps);
    out.q.push_back({density * c.x, density * c.y, density * c.z});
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
               const ProjectOptions& options, double* pixels, PosePoints& out) {
  check_request(view, options);
  check_pose_request(options);
  const VolumeGeometry& geom = plan.geometry;
  const int threads = plan.threads;
  const QuadratureBudget budget = quadrature_budget<T>(plan);
  // Per node: the gather's value and gradient, and what is kept (t, q, the value)
  const double kept = 2 * sizeof(double) + sizeof(Vec3c) + sizeof(std::complex<double>);
  const double per_node = 4 * sizeof(std::complex<T>) + kept;
  ViewNodes nodes;
  view_nodes(geom, G.centre, view, options, budget, per_node,
             ImageTransform<T>::bytes(view.width, view.height, budget.image, threads),
             plan.limit(options.memory_limit), threads, nodes);
  const std::size_t n = nodes.size();
  std::vector<std::complex<T>> value(n);
  std::vector<std::array<std::complex<T>, 3>> grad(n);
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
  out.value.resize(n);
  out.q.resize(n);
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    gather(G, taps, nodes.kappa.data(), static_cast<std::size_t>(j0), static_cast<std::size_t>(j1),
           value.data(), grad.data());
    for (std::int64_t j = j0; j < j1; ++j) {
      const std::complex<double> f = nodes.factor[j], v(value[j]);
      const Vec3 re = D * Vec3{scale.x * grad[j][0].real(), scale.y * grad[j][1].real(),
                               scale.z * grad[j][2].real()};
      const Vec3 im = D * Vec3{scale.x * grad[j][0].imag(), scale.y * grad[j][1].imag(),
                               scale.z * grad[j][2].imag()};
      Vec3c fh;
      for (int a = 0; a < 3; ++a)
        fh[a] =
            f * (std::complex<double>(re[a], im[a]) + std::complex<double>(0, kTwoPi * rp[a]) * v);
      const Vec3 eta = nodes.rule.k1[j] * e1 + nodes.rule.k2[j] * e2;
      out.q[j] = cross(eta, fh);
      out.value[j] = f * v;
      value[j] = std::complex<T>(out.value[j]);
    }
  });
  image_from_values(nodes, view, budget, value.data(), threads, pixels);
  out.t1 = std::move(nodes.t1);
  out.t2 = std::move(nodes.t2);
  edge_points(plan, G, view, options, nodes, budget.rule, out);
}

}  // namespace
}  // namespace detail

struct PoseProjection::Impl {
  detail::TransformPlan plan;
  bool single = false;
  std::vector<View> views;
  std::vector<std::size_t> offsets;
  std::vector<double> stack;
  std::vector<detail::PosePoints> points;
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
  impl_ = std::make_unique<Impl>(Impl{plan, single != nullptr, {}, {}, {}, {}});
  Impl& s = *impl_;
  s.offsets.push_back(0);
  for (const View& v : views) {
    detail::check_request(v, options);
    s.offsets.push_back(s.offsets.back() + static_cast<std::size_t>(v.width) * v.height);
  }
  require_memory(static_cast<double>(s.offsets.back()) * sizeof(double),
                 plan.limit(options.memory_limit), "the pose projections' images");
  s.stack.assign(s.offsets.back(), 0.0);
  s.points.resize(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    ProjectOptions o = options;
    if (!ctfs.empty()) o.ctf = ctfs[i];
    double* pixels = s.stack.data() + s.offsets[i];
    if (single)
      detail::pose_view(plan, *single, views[i], pivots[i], o, pixels, s.points[i]);
    else
      detail::pose_view(plan, *dbl, views[i], pivots[i], o, pixels, s.points[i]);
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
  for (const auto& p : impl_->points)
    b += p.t1.size() * 2 * sizeof(double) + p.q.size() * sizeof(p.q[0]) +
         p.value.size() * sizeof(p.value[0]);
  return b;
}

namespace {

template <typename T>
PoseGradient view_gradient(const detail::TransformPlan& plan, const View& view,
                           const detail::PosePoints& p, const double* grad) {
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
    out[i] = s.single ? view_gradient<float>(s.plan, s.views[i], s.points[i], g)
                      : view_gradient<double>(s.plan, s.views[i], s.points[i], g);
  }
  return out;
}

}  // namespace fvr
