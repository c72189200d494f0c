// Reconstruction: direct Fourier (gridding with density compensation) and least squares by
// conjugate gradients (or projected, accelerated gradient steps for x >= 0) on the projector.
#include "fvr/reconstruction.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/projector.h"
#include "fvr/threads.h"
#include "resample/taps.h"
#include "tomography/backprojection_grid.h"
#include "tomography/plane_ridge.h"
#include "tomography/preconditioner.h"
#include "tomography/tilt_series.h"
#include "tomography/wiener.h"
#include "view/slice_geometry.h"

namespace fvr {

std::string to_string(ReconstructionMethod m) {
  return m == ReconstructionMethod::fourier ? "fourier" : "cg";
}

std::string to_string(FourierGridding g) {
  return g == FourierGridding::automatic ? "auto" : "3d";
}

FourierGridding parse_fourier_gridding(const std::string& name) {
  if (name == "auto") return FourierGridding::automatic;
  if (name == "3d") return FourierGridding::volume;
  throw UsageError("unknown gridding '" + name + "' (auto or 3d)");
}

namespace {

void check_input(const VolumeGeometry& grid, const std::vector<View>& views,
                 const std::vector<Image>& images, const ReconstructionOptions& opt) {
  detail::check_grid(grid);
  if (views.empty()) throw UsageError("no views to reconstruct from");
  if (views.size() != images.size())
    throw UsageError(std::to_string(images.size()) + " images for " + std::to_string(views.size()) +
                     " views");
  for (std::size_t i = 0; i < views.size(); ++i) {
    const View& v = views[i];
    const Image& img = images[i];
    if (img.width != v.width || img.height != v.height ||
        img.pixels.size() != static_cast<std::size_t>(img.width) * img.height)
      throw UsageError("image " + std::to_string(i) + " is " + std::to_string(img.width) + "x" +
                       std::to_string(img.height) + " but its view is " + std::to_string(v.width) +
                       "x" + std::to_string(v.height));
    const auto bad = std::count_if(img.pixels.begin(), img.pixels.end(),
                                   [](float p) { return !std::isfinite(p); });
    if (bad > 0)
      throw Error("image " + std::to_string(i) + " has " + std::to_string(bad) +
                  " NaN or infinite pixels");
  }
  if (opt.iterations < 1 || opt.iterations > 100000)
    throw UsageError("iterations must be 1 to 100000");
  if (!(opt.tikhonov >= 0) || !std::isfinite(opt.tikhonov))
    throw UsageError("the Tikhonov weight must be finite and >= 0");
  if (opt.spectrum.transform != Transform::fourier)
    throw UsageError("reconstruction works on the Fourier spectrum only");
  if (!opt.ctfs.empty() && opt.ctfs.size() != views.size())
    throw UsageError(std::to_string(opt.ctfs.size()) + " CTFs for " + std::to_string(views.size()) +
                     " views");
  for (const Ctf& c : opt.ctfs)
    if (c.enabled) c.check();
  if (!(opt.wiener_snr >= 0) || !std::isfinite(opt.wiener_snr))
    throw OptionError("wiener_snr", "the Wiener SNR must be finite and >= 0");
}

// The slab a plane's sample stands for is 1 / (kSlabFactor D_u) thick: narrower than the scale
// on which the spectrum of an object D_u thick is smooth, so that the crowding of the planes
// near a line they share (a tilt axis) or the origin is resolved; one Pipe-Menon step then
// evens out what is left within a kernel's width. Chosen on blob tilt series (32^3 from 90
// views, 64^3 from 180): relative L2 errors 7.0e-3 and 5.2e-3, against 2.1e-2 and 1.1e-2
// without the step, 5.4e-2 on the first with slabs 1 / D_u and no step; a second step gains
// 20% more for 60% more time.
constexpr double kSlabFactor = 3;
constexpr int kFourierWidth = 3;
// Through CTFs, Kaiser-Bessel of width 2: noise and the CTFs' point spread beyond the box bound
// the error, not the kernel (bench/relion_reconstruct.py, 128^3 from 5000 particles at SNR 0.1:
// relative L2 0.0814 at width 2, 0.0819 at 3, in 0.87 of the time)
constexpr int kCtfFourierWidth = 2;
// Pipe-Menon steps of the plane-by-plane path (its weights are computed once for all planes,
// so more steps cost nothing that counts)
constexpr int kPlaneRefinements = 5;
// The images keep the settings' period (2 by default): a shorter one is faster but doubles the
// error on band-limited volumes, above filtered back-projection's, and so does padding 1.5
// (bench/results/design-choices.txt).

// The density of the views' central planes at the samples of view v: sum over the views u of
// D_u tri(D_u eta . n_u), a plane smeared over the 1 / D_u its samples stand for (D_u the
// grid's thickness along u: the spectrum of an object that thick is smooth on that scale,
// Radermacher's weighting of back-projections), row by row (plane_ridge.h). Indexed
// [(k2 + L2/2) (L1/2 + 1) + k1].
std::vector<double> plane_density(const detail::SliceGrid& s, const View& v,
                                  const std::vector<View>& views,
                                  const std::vector<double>& thickness, int threads) {
  const long half = s.L1 / 2 + 1, rows = s.L2 + 1;
  std::vector<double> dens(static_cast<std::size_t>(rows * half), 0.0);
  const Vec3 e1 = v.right, e2 = -v.up;
  parallel_for(rows, threads, [&](std::int64_t r0, std::int64_t r1) {
    for (std::size_t u = 0; u < views.size(); ++u) {
      const double a = s.d1 * dot(e1, views[u].direction), b = s.d2 * dot(e2, views[u].direction);
      for (long r = r0; r < r1; ++r)
        detail::add_plane_ridge(dens.data() + r * half, half, a,
                                static_cast<double>(r - s.L2 / 2) * b, thickness[u]);
    }
  });
  return dens;
}

// The columns m_x = 0 and M_x/2 of a gridded sum hold what was spread there from kappa_x >= 0
// only; the value at m is the sum of theirs at m and -m (conjugated for a spectrum), times
// `scale`. The ghosts folded first.
template <typename T>
void pair_edge_columns(detail::SpectrumGrid<T>& G, bool spectrum, double scale, int threads) {
  detail::fold_ghosts(G, threads, spectrum);
  for (const long x : {0L, G.padded[0] / 2})
    for (long z = 0; z < G.padded[2]; ++z)
      for (long y = 0; y < G.padded[1]; ++y) {
        const long ym = (G.padded[1] - y) % G.padded[1], zm = (G.padded[2] - z) % G.padded[2];
        if (std::make_pair(z, y) > std::make_pair(zm, ym)) continue;
        std::complex<T>& a = *G.at(x, y, z);
        std::complex<T>& b = *G.at(x, ym, zm);
        const std::complex<T> u = a, v = b;
        const auto mate = [&](std::complex<T> w) { return spectrum ? std::conj(w) : w; };
        a = static_cast<T>(scale) * (u + mate(v));
        b = static_cast<T>(scale) * (v + mate(u));
      }
}

// How many image samples make one independent observation in a stated SNR's Wiener term: the
// images are transformed at twice their size, so neighbouring samples share their noise. With
// the SNR fitted per shell from the images' spectra (64^3 from 1000 particles at SNR 0.1), the
// relative L2 was 0.118 at 2, against 0.128 at 1, 0.124 at 4, 0.153 at 0.5 and 0.145 at 8.
constexpr double kWienerSamples = 2;

// The data grid N (sums of K c G) divided, point by point, by the sums grid's C (sums of K c^2)
// plus the Wiener term: N <- I N / (C + lambda(|k|)), I the kernel's integral (so that where
// samples are dense the grid holds the spectrum convolved with the kernel, which the
// premultiplication undoes).
template <typename T>
void wiener_divide(const detail::SpectrumGrid<T>& sums, detail::SpectrumGrid<T>& data,
                   const VolumeGeometry& geom, const Kernel& kernel, const detail::WienerTerm& term,
                   int threads) {
  const double integral = std::pow(kernel.spatial(0), 3), floor = 1e-6 * std::pow(kernel(0), 3);
  const auto& M = data.padded;
  const detail::GridFrequency frequency(geom, M);
  parallel_for(M[2], threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < M[1]; ++y)
        for (long x = 0; x <= M[0] / 2; ++x) {
          const double den = sums.at(x, y, z)->real() + term.at(frequency(x, y, z));
          std::complex<T>& n = *data.at(x, y, z);
          n = den > floor && std::isfinite(den)
                  ? std::complex<T>(std::complex<double>(n) * (integral / den))
                  : std::complex<T>(0);
        }
  });
}

// Direct Fourier reconstruction. Every view's image transform, divided by the forward's unit
// factor, is the volume's spectrum at the view's slice samples (projection-slice theorem).
// Gridded with the kernel, each sample weighted by the volume of frequency space it stands for
// (rho, grid units), the samples give the spectrum convolved with the kernel; the inverse
// transform divided by the kernel's spatial response (the premultiplication) is the volume.
// rho starts as the sample's cell d1 d2 over the planes' density there (plane_density), then
// `refinements` steps of Pipe and Menon's rho <- rho S K^(0) / (W W^T rho) (W the kernel's
// interpolation at the samples, S its taps' sum, K^(0) its integral) make the gridded density
// uniform where the planes crowd within a kernel's width (near the origin, a common axis).
template <typename T>
void direct_fourier(const detail::TransformPlan& plan, const std::vector<View>& views,
                    const std::vector<Image>& images, float* out) {
  const VolumeGeometry& geom = plan.geometry;
  const Kernel& kernel = plan.kernel;
  const int threads = plan.threads;
  using C = std::complex<T>;
  std::vector<double> thickness(views.size());
  for (std::size_t u = 0; u < views.size(); ++u)
    thickness[u] = 2 * geom.projected_half_extent(views[u].direction) * kSlabFactor;
  // The grid the weights are gridded on, and the one the data is
  auto density = std::make_unique<detail::AdjointGrid<T>>(plan);
  detail::AdjointGrid<T> acc(plan);
  double cells = 1;  // grid cells per unit of index frequency cubed
  for (int a = 0; a < 3; ++a) cells *= static_cast<double>(acc.grid.padded[a]);
  // The first weights: a sample's cell over the planes' density there, in grid units
  const auto first_weights = [&](const detail::SliceGrid& s, std::size_t view,
                                 const std::vector<detail::SliceSample>& samples) {
    const std::vector<double> dens = plane_density(s, views[view], views, thickness, threads);
    const long row = s.L1 / 2 + 1;
    std::vector<double> rho(samples.size());
    for (std::size_t q = 0; q < samples.size(); ++q) {
      const detail::SliceSample& p = samples[q];
      rho[q] = p.density * s.scale * cells /
               dens[static_cast<std::size_t>((p.k2 + s.L2 / 2) * row + p.k1)];
    }
    return rho;
  };
  // Each view's first weights, kept for the second pass (float: they are weights to a few
  // digits, and the slab the planes smear over is chosen no finer)
  std::vector<std::vector<float>> first(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    const detail::SliceGrid s = density->slice(views[i]);
    const auto samples = detail::slice_sample_list(s, threads);
    const std::vector<double> rho = first_weights(s, i, samples);
    density->spread_all(samples, std::vector<C>(rho.begin(), rho.end()));
    first[i].assign(rho.begin(), rho.end());
  }
  detail::fold_ghosts(density->grid, threads, false);
  // The m_x = 0 column holds what was spread there from kappa_x >= 0 only; m and -m share it
  auto& D = density->grid;
  for (long z = 0; z < D.padded[2]; ++z)
    for (long y = 0; y < D.padded[1]; ++y) {
      const long ym = (D.padded[1] - y) % D.padded[1], zm = (D.padded[2] - z) % D.padded[2];
      if (std::make_pair(z, y) > std::make_pair(zm, ym)) continue;
      const C sum = *D.at(0, y, z) + *D.at(0, ym, zm);
      *D.at(0, y, z) = *D.at(0, ym, zm) = sum;
    }
  detail::fill_ghosts(D, threads);
  // One Pipe-Menon step, then the weighted samples of the volume's spectrum gridded
  const double target = std::pow(detail::tap_sum(kernel), 3) * std::pow(kernel.spatial(0), 3);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const detail::SliceGrid s = acc.slice(views[i]);
    const auto samples = detail::slice_sample_list(s, threads);
    const std::vector<float> rho = std::move(first[i]);
    std::vector<C> d(samples.size());
    detail::gather(D, kernel, samples, d.data(), threads);
    detail::FftwArray<C> half;
    acc.image_spectrum(s, views[i], images[i].pixels.data(), half);
    std::vector<C> values(samples.size());
    const double norm = 1.0 / (static_cast<double>(s.L1) * s.L2);
    for (std::size_t q = 0; q < samples.size(); ++q) {
      const detail::SliceSample& p = samples[q];
      const double dq = d[q].real();
      const double w = dq > 0 ? rho[q] * target / dq : rho[q];
      // The spectrum at the sample: the transform over the forward's unit factor
      const std::complex<double> g =
          std::complex<double>(half[p.index]) * norm * p.weight / p.factor * w;
      values[q] = C(p.mirrored ? std::conj(g) : g);
    }
    acc.spread_all(samples, values);
  }
  density.reset();
  acc.output_scale = 1 / cells;
  acc.finish(out, false);
}

// Direct Fourier reconstruction through CTFs (wiener.h): every image sample, times its CTF c,
// gridded with the kernel, and c^2 onto a second grid in the same pass; the first divided by
// the second plus the Wiener term on the grid, then transformed as direct_fourier's. The ratio
// evens out the planes' density itself, so the plane-density weights (whose cost grows with
// the square of the views' number) are not needed: many views through many CTFs is the case
// this serves.
// The CTF at a sample, to the precision of the grid it goes onto: for float grids the sine of
// the phase reduced to [-pi, pi] in double, then taken in float (the phase reaches hundreds of
// radians at high frequency; the double sine was a tenth of the pass's time)
template <typename T>
double ctf_value(const Ctf::Terms& t, double kx, double ky) {
  if constexpr (sizeof(T) == sizeof(double)) {
    return t.value(kx, ky);
  } else {
    constexpr double kTwoPi = 2 * std::numbers::pi;
    const double x = t.phase(kx, ky), r = x - kTwoPi * std::nearbyint(x / kTwoPi);
    return -std::sin(static_cast<float>(r)) * t.envelope(kx * kx + ky * ky);
  }
}

// The views i = first, first + stride, ... spread onto one pair of grids, single threaded
// (the threads share the views, not the samples of one view).
template <typename T>
void ctf_views(detail::AdjointGrid<T>& data, detail::AdjointGrid<T>& sums,
               const std::vector<View>& views, const std::vector<Image>& images,
               const std::vector<Ctf>& ctfs, std::size_t first, std::size_t stride) {
  using C = std::complex<T>;
  for (std::size_t i = first; i < views.size(); i += stride) {
    const detail::SliceGrid s = data.slice(views[i]);
    // The samples within the images' Nyquist circle
    const auto samples = detail::slice_sample_list(s, 1, 0.5 / views[i].pixel_spacing);
    const std::optional<Ctf::Terms> t =
        ctfs[i].enabled ? std::optional(ctfs[i].terms()) : std::nullopt;
    detail::FftwArray<C> half;
    data.image_spectrum(s, views[i], images[i].pixels.data(), half);
    std::vector<C> values(samples.size());
    std::vector<T> c2(samples.size());
    const double norm = 1.0 / (static_cast<double>(s.L1) * s.L2);
    for (std::size_t q = 0; q < samples.size(); ++q) {
      const detail::SliceSample& p = samples[q];
      // Phase-flipped images: |c| (exact at the box's own frequencies, every other sample of
      // the slice's twice-wider period)
      double c = t ? ctf_value<T>(*t, p.k1 * s.d1, p.k2 * s.d2) : 1.0;
      if (ctfs[i].phase_flipped) c = std::abs(c);
      // The spectrum at the sample: the transform over the forward's unit factor
      const std::complex<double> g = std::complex<double>(half[p.index]) * std::conj(p.factor) *
                                     (norm * p.weight * p.density * c / std::norm(p.factor));
      values[q] = C(p.mirrored ? std::conj(g) : g);
      c2[q] = static_cast<T>(p.density * c * c);
    }
    data.spread_all(samples, values, &sums.grid, &c2);
  }
}

// Direct Fourier reconstruction through CTFs (wiener.h): every image sample, times its CTF c,
// gridded with the kernel, and c^2 onto a second grid in the same pass; the first divided by
// the second plus the Wiener term on the grid, then transformed as direct_fourier's. The ratio
// evens out the planes' density itself, so the plane-density weights (whose cost grows with
// the square of the views' number) are not needed: many views through many CTFs is the case
// this serves. Each of `pairs` threads spreads every pairs-th view onto a pair of grids of its
// own; with snr 0 the even and the odd pairs are the two half-sets the term comes from.
template <typename T>
void ctf_fourier(const detail::TransformPlan& plan, const std::vector<View>& views,
                 const std::vector<Image>& images, const std::vector<Ctf>& ctfs, double snr,
                 int pairs, ReconstructionReport& report, float* out) {
  detail::TransformPlan own = plan;
  own.threads = 1;
  std::vector<std::unique_ptr<detail::AdjointGrid<T>>> data(pairs), sums(pairs);
  for (int k = 0; k < pairs; ++k) {
    data[k] = std::make_unique<detail::AdjointGrid<T>>(own);
    sums[k] = std::make_unique<detail::AdjointGrid<T>>(own);
  }
  parallel_for(pairs, std::min(pairs, plan.threads), [&](std::int64_t k0, std::int64_t k1) {
    for (std::int64_t k = k0; k < k1; ++k)
      ctf_views(*data[k], *sums[k], views, images, ctfs, static_cast<std::size_t>(k),
                static_cast<std::size_t>(pairs));
  });
  // Into pairs 0 and 1, the two half-sets (or all into 0 for a stated SNR)
  const std::size_t count = data[0]->grid.data.size();
  const auto add = [&](detail::AdjointGrid<T>& to, detail::AdjointGrid<T>& from) {
    std::complex<T>* x = to.grid.data.data();
    const std::complex<T>* y = from.grid.data.data();
    parallel_for(static_cast<std::int64_t>(count), plan.threads,
                 [&](std::int64_t j0, std::int64_t j1) {
                   for (std::int64_t j = j0; j < j1; ++j) x[j] += y[j];
                 });
  };
  const int halves = snr > 0 ? 1 : 2;
  for (int k = halves; k < pairs; ++k) {
    add(*data[k % halves], *data[k]);
    add(*sums[k % halves], *sums[k]);
    data[k].reset();
    sums[k].reset();
  }
  for (int h = 0; h < halves; ++h) {
    pair_edge_columns(data[h]->grid, true, 0.5, plan.threads);
    pair_edge_columns(sums[h]->grid, false, 1.0, plan.threads);
  }
  detail::WienerTerm term{0, {kWienerSamples * std::pow(plan.kernel(0), 3) / snr}};
  if (snr == 0) {
    double step = 0;
    for (const View& v : views)
      step = std::max(step, 1 / (std::max(v.width, v.height) * v.pixel_spacing));
    term = detail::half_set_term(data[0]->grid, sums[0]->grid, data[1]->grid, sums[1]->grid,
                                 plan.geometry, step, plan.threads, report.fsc);
    report.fsc_step = step;
    add(*data[0], *data[1]);
    add(*sums[0], *sums[1]);
    data[1].reset();
    sums[1].reset();
  }
  double cells = 1;  // grid cells per unit of index frequency cubed
  for (int a = 0; a < 3; ++a) cells *= static_cast<double>(data[0]->grid.padded[a]);
  wiener_divide(sums[0]->grid, data[0]->grid, plan.geometry, plan.kernel, term, plan.threads);
  sums[0].reset();
  data[0]->plan.threads = plan.threads;
  data[0]->output_scale = 1 / cells;
  data[0]->finish(out, false, false);
}

double dot_product(const std::vector<double>& a, const std::vector<double>& b) {
  long double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += static_cast<long double>(a[i]) * b[i];
  return static_cast<double>(s);
}

double norm2(const std::vector<double>& v) {
  return dot_product(v, v);
}

// Least squares by CGLS: conjugate gradients on (A^T A + lambda) x = A^T b without forming the
// normal equations; with a preconditioner P (symmetric positive definite), the same on
// P (A^T A + lambda) x = P A^T b: the same solution in fewer iterations. Each iterate minimises
// |A x - b|^2 + lambda |x|^2 over a growing space, so that never grows (for lambda = 0: the
// residual |A x - b|).
std::vector<double> cgls(const Projector& A, const std::vector<double>& b, std::vector<double> x,
                         detail::Preconditioner* P, const ReconstructionOptions& opt,
                         ReconstructionReport& report) {
  const double lambda = opt.tikhonov, bnorm = std::sqrt(norm2(b));
  std::vector<double> r(A.stack_size()), s(A.volume_size()), q(A.stack_size()), z;
  // The normal equations' residual s = A^T r - lambda x (the descent direction) and its
  // preconditioned z (s itself without P)
  const auto descent = [&] {
    A.adjoint(r, s);
    for (std::size_t i = 0; i < x.size(); ++i) s[i] -= lambda * x[i];
    if (P) P->apply(s, z);
  };
  if (P) z.resize(s.size());
  const std::vector<double>& d = P ? z : s;
  A.forward(x, r);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = b[i] - r[i];
  descent();
  std::vector<double> p = d;
  double gamma = dot_product(s, d);
  for (int it = 1; it <= opt.iterations && gamma > 0; ++it) {
    A.forward(p, q);
    const double delta = norm2(q) + lambda * norm2(p);
    if (!(delta > 0)) break;
    const double alpha = gamma / delta;
    for (std::size_t i = 0; i < x.size(); ++i) x[i] += alpha * p[i];
    for (std::size_t i = 0; i < r.size(); ++i) r[i] -= alpha * q[i];
    descent();
    const double gamma_new = dot_product(s, d), beta = gamma_new / gamma;
    gamma = gamma_new;
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = d[i] + beta * p[i];
    const double residual = bnorm > 0 ? std::sqrt(norm2(r)) / bnorm : 0;
    report.residuals.push_back(residual);
    report.iterations = it;
    if (opt.progress) opt.progress(it, residual);
  }
  return x;
}

// x >= 0: accelerated projected gradient (FISTA) on |A x - b|^2 / 2 + lambda |x|^2 / 2 with the
// step 1 / L, L >= |A^T A| + lambda from power iterations; the objective falls monotonically
// in the non-accelerated form and at the rate 1/k^2 in this one.
std::vector<double> projected_gradient(const Projector& A, const std::vector<double>& b,
                                       std::vector<double> x, const ReconstructionOptions& opt,
                                       ReconstructionReport& report) {
  const std::size_t n = A.volume_size();
  const double lambda = opt.tikhonov, bnorm = std::sqrt(norm2(b));
  std::vector<double> v(n), av(A.stack_size()), atav(n);
  std::mt19937_64 gen(1);
  std::uniform_real_distribution<> u(0, 1);
  for (auto& e : v) e = u(gen);
  double L = 0;
  for (int k = 0; k < 8; ++k) {
    const double nv = std::sqrt(norm2(v));
    for (auto& e : v) e /= nv;
    A.forward(v, av);
    A.adjoint(av, atav);
    L = std::sqrt(norm2(atav));
    v = atav;
  }
  L = 1.05 * L + lambda;
  for (auto& e : x) e = std::max(0.0, e);
  std::vector<double> y = x, x_old(n), r(A.stack_size()), g(n);
  double t = 1;
  for (int it = 1; it <= opt.iterations; ++it) {
    A.forward(y, r);
    for (std::size_t i = 0; i < r.size(); ++i) r[i] -= b[i];
    A.adjoint(r, g);
    x_old = x;
    for (std::size_t i = 0; i < n; ++i) x[i] = std::max(0.0, y[i] - (g[i] + lambda * y[i]) / L);
    const double t_new = (1 + std::sqrt(1 + 4 * t * t)) / 2;
    for (std::size_t i = 0; i < n; ++i) y[i] = x[i] + (t - 1) / t_new * (x[i] - x_old[i]);
    t = t_new;
    // The residual of the iterate x (one more projection each iteration is its price; the
    // residual at y is what the step used)
    const double residual = bnorm > 0 ? std::sqrt(norm2(r)) / bnorm : 0;
    report.residuals.push_back(residual);
    report.iterations = it;
    if (opt.progress) opt.progress(it, residual);
  }
  return x;
}

}  // namespace

Volume reconstruct(const VolumeGeometry& grid, const std::vector<View>& views,
                   const std::vector<Image>& images, const ReconstructionOptions& opt,
                   ReconstructionReport* report) {
  check_input(grid, views, images, opt);
  ReconstructionReport local;
  ReconstructionReport& rep = report ? *report : local;
  rep = ReconstructionReport{};
  const detail::TransformPlan plan(grid, opt.spectrum);
  const Settings& settings = plan.settings;
  const bool any_ctf =
      std::any_of(opt.ctfs.begin(), opt.ctfs.end(), [](const Ctf& c) { return c.enabled; });
  // The direct Fourier pass, premultiplied always: unless a kernel or tolerance was asked for,
  // Kaiser-Bessel of width 3 (the density of the planes, not the kernel, limits its error:
  // bench/results/design-choices.txt)
  SpectrumOptions fourier_options = opt.spectrum;
  fourier_options.premultiply = true;
  const SpectrumOptions& so = opt.spectrum;
  if (!so.kernel && so.kernel_width == 0 && so.tolerance == 0 && !so.custom_kernel) {
    fourier_options.kernel = KernelType::kaiser_bessel;
    fourier_options.kernel_width = any_ctf ? kCtfFourierWidth : kFourierWidth;
  }
  const detail::TransformPlan fourier(grid, fourier_options);
  const Settings& fourier_settings = fourier.settings;
  rep.settings = opt.method == ReconstructionMethod::fourier ? fourier_settings : settings;
  const int threads = plan.threads;
  // The plane-by-plane path where the views separate
  std::optional<detail::TiltAxis> tilt;
  // (not through CTFs: their Wiener weights are the 3-D path's)
  if (opt.gridding == FourierGridding::automatic && !any_ctf)
    tilt = detail::find_tilt_axis(grid, views);
  rep.tilt_axis = tilt ? tilt->axis : -1;
  // What it holds at once, before anything is allocated: the fourier pass's grids (two 3-D
  // spectra, the density's and the data's, and the views' first weights; or the planes'
  // samples and grids), then for cg the projector's spectrum and its adjoint's, the iterates
  // and the stacks; and the volume
  double pixels = 0, first_weights = 0;
  for (const View& v : views) {
    pixels += static_cast<double>(v.width) * v.height;
    if (tilt) continue;
    const auto L =
        detail::slice_period(detail::slice_period_needed(grid, v, fourier_settings.period));
    first_weights += (L[0] / 2 + 1.0) * L[1] * sizeof(float);
  }
  const double voxels = static_cast<double>(grid.voxel_count());
  const bool iterative = opt.method == ReconstructionMethod::cg;
  // Through CTFs, a pair of grids for each thread that the memory allows (ctf_fourier)
  const double pair_bytes = 2 * Spectrum::estimate_bytes(grid.size, fourier_settings);
  int pairs = 1;
  if (any_ctf) {
    const double room = static_cast<double>(opt.spectrum.memory_limit ? opt.spectrum.memory_limit
                                                                      : available_memory());
    // Two half-sets at least when the Wiener term comes from them
    const int least = opt.wiener_snr > 0 ? 1 : 2;
    pairs = std::max(least,
                     static_cast<int>(std::clamp<double>(std::floor(0.8 * room / pair_bytes), 1,
                                                         std::min<double>(threads, views.size()))));
    if (least == 2 && pairs % 2 == 1) --pairs;
    if (views.size() < 2 && least == 2)
      throw UsageError(
          "the Wiener term fitted from two half-sets needs 2 views or more; state "
          "the SNR");
  }
  const double fourier_bytes =
      tilt      ? detail::tilt_series_bytes(grid, views, *tilt, fourier_settings, threads)
      : any_ctf ? pairs * pair_bytes
                : pair_bytes + first_weights;
  const bool preconditioned = iterative && opt.precondition && !opt.nonnegative;
  const double cg_bytes =
      iterative
          ? 2 * Spectrum::estimate_bytes(grid.size, settings) + 5 * voxels * 8 + 3 * pixels * 8 +
                (preconditioned ? voxels * 8 + detail::Preconditioner::bytes(grid) : 0)
          : 0;
  require_memory(std::max(fourier_bytes, cg_bytes) + 4 * voxels, opt.spectrum.memory_limit,
                 "the " + to_string(opt.method) + " reconstruction of the " +
                     std::to_string(grid.size[0]) + "x" + std::to_string(grid.size[1]) + "x" +
                     std::to_string(grid.size[2]) + " grid");
  Volume out(grid.size, grid.spacing, grid.origin, grid.direction);
  const auto fourier_into = [&](float* volume) {
    if (any_ctf) {
      if (fourier.single())
        ctf_fourier<float>(fourier, views, images, opt.ctfs, opt.wiener_snr, pairs, rep, volume);
      else
        ctf_fourier<double>(fourier, views, images, opt.ctfs, opt.wiener_snr, pairs, rep, volume);
    } else if (tilt) {
      if (fourier.single())
        detail::tilt_series_fourier<float>(fourier, views, images, *tilt, kSlabFactor,
                                           kPlaneRefinements, volume);
      else
        detail::tilt_series_fourier<double>(fourier, views, images, *tilt, kSlabFactor,
                                            kPlaneRefinements, volume);
    } else if (fourier.single())
      direct_fourier<float>(fourier, views, images, volume);
    else
      direct_fourier<double>(fourier, views, images, volume);
  };
  if (opt.method == ReconstructionMethod::fourier) {
    fourier_into(out.data.data());
    return out;
  }

  // Started from the direct Fourier reconstruction: the normal equations are ill-conditioned
  // (A^T A weighs each frequency by the density of the planes, 1 / |eta| for a tilt series) and
  // conjugate gradients from zero spend their first iterations on what that gets in one pass.
  // Its grids are freed before the projector's spectrum is made.
  // (through CTFs, the Wiener-filtered pass: a start biased towards the regularised map, from
  // which the iterations go on to the least-squares solution)
  fourier_into(out.data.data());
  const Projector A(grid, views, opt.spectrum, opt.ctfs);
  std::unique_ptr<detail::Preconditioner> P;
  if (preconditioned) P = std::make_unique<detail::Preconditioner>(grid, views, threads);
  rep.preconditioned = preconditioned;
  std::vector<double> b(A.stack_size());
  for (std::size_t i = 0; i < views.size(); ++i)
    std::copy(images[i].pixels.begin(), images[i].pixels.end(), b.begin() + A.offset(i));
  std::vector<double> x0(out.data.begin(), out.data.end());
  const std::vector<double> x = opt.nonnegative ? projected_gradient(A, b, std::move(x0), opt, rep)
                                                : cgls(A, b, std::move(x0), P.get(), opt, rep);
  std::transform(x.begin(), x.end(), out.data.begin(),
                 [](double v) { return static_cast<float>(v); });
  return out;
}

}  // namespace fvr
