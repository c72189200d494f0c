// Direct Fourier reconstruction of a tilt series, one plane across the tilt axis at a time
// (tilt_series.h). In a plane with in-plane grid axes g1, g2 (spacings h1, h2, padded sizes
// P1, P2, centre voxel x_c), row b of view v holds the projection p(s) of that plane along
// the view's direction d, s along its right vector r from pixel 0 at p0. With the 1-D
// transform P_k = sum_a p_a exp(-2 pi i k a / L) of the row zero-extended to the view's
// period L (pixels of spacing ps), the plane's spectrum about x_c at eta = k r / (L ps) is
// F_c(eta) = ps P_k exp(2 pi i k r.(x_c - p0) / (L ps)) (projection-slice theorem). Gridded
// with weights rho (the world-frequency area each sample stands for) at index frequencies
// kappa_i = h_i eta.g_i, scaled by P_i: G(m) = sum_q rho_q F_c(eta_q) K(m - P kappa_q); the
// inverse DFT of G at n - c, divided by the kernel's spatial response on both axes, is the
// plane's voxel n. Each sample at eta comes with its mirror at -eta (conj F_c), so the
// inverse is real: two planes go through one complex grid, the first as its real part, the
// second as its imaginary part.
#include "tomography/tilt_series.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <map>
#include <memory>
#include <numbers>

#include "fvr/threads.h"
#include "resample/spectrum_grid.h"
#include "resample/taps.h"
#include "resample/width_dispatch.h"
#include "util/fft_plans.h"
#include "util/instantiate.h"
#include "view/slice_geometry.h"

namespace fvr::detail {

namespace {

// The geometry separates when a row stays within this many voxels of its plane (and row 0
// lies this near a voxel plane): below the gridding's own error by orders, above the rounding
// of direction cosines read from files (6 to 7 digits).
constexpr double kMaxDrift = 1e-4;

// The plane across the tilt axis: its two grid axes and their padded transform.
struct PlaneGrid {
  int j1 = 0, j2 = 1;
  long n1 = 0, n2 = 0, P1 = 0, P2 = 0, c1 = 0, c2 = 0;
  double h1 = 1, h2 = 1;
  Vec3 g1, g2;
};

PlaneGrid plane_grid(const VolumeGeometry& g, const TiltAxis& tilt, const Settings& settings) {
  PlaneGrid p;
  p.j1 = tilt.axis == 0 ? 1 : 0;
  p.j2 = tilt.axis == 2 ? 1 : 2;
  const std::array<long, 3> padded = padded_size_for(g.size, settings);
  p.n1 = static_cast<long>(g.size[p.j1]);
  p.n2 = static_cast<long>(g.size[p.j2]);
  p.P1 = padded[p.j1];
  p.P2 = padded[p.j2];
  p.c1 = p.n1 / 2;
  p.c2 = p.n2 / 2;
  p.h1 = g.spacing[p.j1];
  p.h2 = g.spacing[p.j2];
  p.g1 = g.direction.column(p.j1);
  p.g2 = g.direction.column(p.j2);
  return p;
}

// The period (1-D transform size) of each view's rows and the samples k = 0 .. kmax of the
// half line inside the Nyquist box.
struct LineGeometry {
  int L = 0;
  long kmax = -1;
  double d1 = 0;     // world frequency per unit k
  double a1 = 0;     // kappa_1 per unit k
  double a2 = 0;     // kappa_2 per unit k
  double shift = 0;  // r.(x_c - p0)
};

// The row's period: the 3-D slice's along its right vector, with the largest side of the plane
// (the axis's extent does not reach the rows).
int row_period(const VolumeGeometry& g, const PlaneGrid& p, const View& v, double factor) {
  const double side = std::max(p.n1 * p.h1, p.n2 * p.h2);
  return slice_period({axis_period_needed(g, v, v.right, v.width, factor, side), 1.0})[0];
}

LineGeometry line_geometry(const VolumeGeometry& g, const PlaneGrid& p, const View& v,
                           const Settings& settings) {
  LineGeometry l;
  l.L = row_period(g, p, v, settings.period);
  l.d1 = 1.0 / (l.L * v.pixel_spacing);
  l.a1 = l.d1 * dot(v.right, p.g1) * p.h1;
  l.a2 = l.d1 * dot(v.right, p.g2) * p.h2;
  double kmax = l.L / 2;
  for (double a : {l.a1, l.a2})
    if (std::abs(a) > 0) kmax = std::min(kmax, std::floor((0.5 + 1e-9) / std::abs(a)));
  l.kmax = static_cast<long>(kmax);
  const std::array<long, 3> centre{g.size[0] / 2, g.size[1] / 2, g.size[2] / 2};
  l.shift = dot(v.right, centre_world(g, centre) - v.pixel_center(0, 0));
  return l;
}

// The gridding samples of all views, the half lines k = 0 .. kmax: sample e of view v
// (begin[v] <= e < begin[v + 1]) is frequency k[e] of the view's row transform; its taps along
// each plane axis are at idx*[e W + t] with weights w*[e W + t], and its mirror's (at -eta,
// conj F_c) at the reflected indices mid*[e W + t] = (P - idx) mod P with the same weights, so
// that the grid is Hermitian to the last bit and each plane's inverse exactly real. The sample
// at k = 0 is its own mirror: half of it goes each way.
template <typename T>
struct Samples {
  int W = 0;
  std::vector<std::size_t> begin;
  std::vector<std::int32_t> k, idx1, idx2, mid1, mid2;
  std::vector<T> w1, w2;
  std::vector<double> rho;             // grid cells (index-frequency area x P1 P2)
  std::vector<std::complex<T>> coeff;  // rho (world units) x ps x the centring phase
};

template <typename T>
Samples<T> make_samples(const PlaneGrid& p, const std::vector<LineGeometry>& lines,
                        const Kernel& kernel) {
  Samples<T> s;
  s.W = kernel.width();
  const int W = s.W;
  std::size_t count = 0;
  for (const LineGeometry& l : lines) count += static_cast<std::size_t>(l.kmax + 1);
  s.k.reserve(count);
  for (auto* v : {&s.idx1, &s.idx2, &s.mid1, &s.mid2}) v->reserve(count * W);
  s.w1.reserve(count * W);
  s.w2.reserve(count * W);
  double w[16];
  const auto add_taps = [&](double u, long P, std::vector<std::int32_t>& idx,
                            std::vector<std::int32_t>& mid, std::vector<T>& wt) {
    const long m0 = kernel.taps(u, w);
    for (int t = 0; t < W; ++t) {
      const long m = ((m0 + t) % P + P) % P;
      idx.push_back(static_cast<std::int32_t>(m));
      mid.push_back(static_cast<std::int32_t>((P - m) % P));
      wt.push_back(static_cast<T>(w[t]));
    }
  };
  s.begin.push_back(0);
  for (const LineGeometry& l : lines) {
    for (long k = 0; k <= l.kmax; ++k) {
      s.k.push_back(static_cast<std::int32_t>(k));
      add_taps(k * l.a1 * p.P1, p.P1, s.idx1, s.mid1, s.w1);
      add_taps(k * l.a2 * p.P2, p.P2, s.idx2, s.mid2, s.w2);
    }
    s.begin.push_back(s.k.size());
  }
  return s;
}

// The density weights: a sample's length along its line over the lines' density there (each
// line smeared over the 1 / D_u its samples stand for, reconstruction.cpp), then Pipe and
// Menon's steps rho <- rho target / (W W^T rho) on a real grid.
template <typename T>
void density_weights(const VolumeGeometry& g, const PlaneGrid& p, const std::vector<View>& views,
                     const std::vector<LineGeometry>& lines, const Kernel& kernel,
                     double slab_factor, int refinements, int threads, Samples<T>& s) {
  const std::size_t V = views.size();
  std::vector<double> D(V);
  for (std::size_t u = 0; u < V; ++u)
    D[u] = 2 * g.projected_half_extent(views[u].direction) * slab_factor;
  const double cells = p.h1 * p.h2 * static_cast<double>(p.P1) * p.P2;
  s.rho.assign(s.k.size(), 0.0);
  parallel_for(static_cast<std::int64_t>(V), threads, [&](std::int64_t v0, std::int64_t v1) {
    for (std::int64_t v = v0; v < v1; ++v) {
      const LineGeometry& l = lines[v];
      for (std::size_t e = s.begin[v]; e < s.begin[v + 1]; ++e) {
        const Vec3 eta = (s.k[e] * l.d1) * views[v].right;
        double dens = 0;
        for (std::size_t u = 0; u < V; ++u)
          dens += D[u] * std::max(0.0, 1 - D[u] * std::abs(dot(eta, views[u].direction)));
        // the trapezoid rule's half at the row transform's Nyquist frequency (it and its mirror)
        const double trapezoid = 2 * s.k[e] == l.L ? 0.5 : 1.0;
        s.rho[e] = l.d1 * trapezoid / dens * cells;
      }
    }
  });
  const int W = s.W;
  const double target = std::pow(tap_sum(kernel) * kernel.spatial(0), 2);
  std::vector<double> grid(static_cast<std::size_t>(p.P1 * p.P2));
  for (int step = 0; step < refinements; ++step) {
    std::fill(grid.begin(), grid.end(), 0.0);
    for (std::size_t e = 0; e < s.k.size(); ++e) {
      const double half = s.k[e] == 0 ? 0.5 : 1.0;
      for (int t2 = 0; t2 < W; ++t2) {
        double* row = grid.data() + static_cast<std::size_t>(s.idx2[e * W + t2]) * p.P1;
        double* mirror = grid.data() + static_cast<std::size_t>(s.mid2[e * W + t2]) * p.P1;
        const double r = half * s.rho[e] * s.w2[e * W + t2];
        for (int t1 = 0; t1 < W; ++t1) {
          row[s.idx1[e * W + t1]] += r * s.w1[e * W + t1];
          mirror[s.mid1[e * W + t1]] += r * s.w1[e * W + t1];
        }
      }
    }
    parallel_for(
        static_cast<std::int64_t>(s.k.size()), threads, [&](std::int64_t e0, std::int64_t e1) {
          for (std::int64_t e = e0; e < e1; ++e) {
            double d = 0;
            for (int t2 = 0; t2 < W; ++t2) {
              const double* row = grid.data() + static_cast<std::size_t>(s.idx2[e * W + t2]) * p.P1;
              double r = 0;
              for (int t1 = 0; t1 < W; ++t1) r += row[s.idx1[e * W + t1]] * s.w1[e * W + t1];
              d += r * s.w2[e * W + t2];
            }
            if (d > 0) s.rho[e] *= target / d;
          }
        });
  }
  s.coeff.resize(s.k.size());
  for (std::size_t v = 0; v < V; ++v) {
    const LineGeometry& l = lines[v];
    for (std::size_t e = s.begin[v]; e < s.begin[v + 1]; ++e) {
      const double area = s.rho[e] / cells;
      s.coeff[e] = std::complex<T>(views[v].pixel_spacing * area *
                                   std::polar(1.0, kTwoPi * s.k[e] * l.d1 * l.shift));
    }
  }
}

// The samples of two planes' rows (spectra fa, fb per view) and their mirrors spread onto one
// complex grid: the first plane's spectrum a as its Hermitian part, the second's b as i times
// its Hermitian part (the mirror of a + i b is conj(a) + i conj(b)).
template <typename T, int W>
void spread_pair(const Samples<T>& s, std::size_t v, const std::complex<T>* fa,
                 const std::complex<T>* fb, long P1, std::complex<T>* grid) {
  const std::complex<T> i(0, 1);
  for (std::size_t e = s.begin[v]; e < s.begin[v + 1]; ++e) {
    const T half = s.k[e] == 0 ? T(0.5) : T(1);
    const std::complex<T> a = s.coeff[e] * fa[s.k[e]], b = s.coeff[e] * fb[s.k[e]];
    const std::complex<T> val = half * (a + i * b), mval = half * (std::conj(a) + i * std::conj(b));
    const std::int32_t* i1 = &s.idx1[e * W];
    const std::int32_t* i2 = &s.idx2[e * W];
    const std::int32_t* m1 = &s.mid1[e * W];
    const std::int32_t* m2 = &s.mid2[e * W];
    const T* w1 = &s.w1[e * W];
    const T* w2 = &s.w2[e * W];
    for (int t2 = 0; t2 < W; ++t2) {
      std::complex<T>* row = grid + static_cast<std::size_t>(i2[t2]) * P1;
      std::complex<T>* mirror = grid + static_cast<std::size_t>(m2[t2]) * P1;
      const std::complex<T> vr = val * w2[t2], mr = mval * w2[t2];
      for (int t1 = 0; t1 < W; ++t1) {
        row[i1[t1]] += vr * w1[t1];
        mirror[m1[t1]] += mr * w1[t1];
      }
    }
  }
}

}  // namespace

std::optional<TiltAxis> find_tilt_axis(const VolumeGeometry& g, const std::vector<View>& views) {
  if (views.empty()) return std::nullopt;
  const Mat3& M = g.direction;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      if (!(std::abs(dot(M.column(a), M.column(b)) - (a == b ? 1.0 : 0.0)) <= 1e-9))
        return std::nullopt;
  double diagonal = 0;  // the longest ray through the volume
  for (int a = 0; a < 3; ++a) diagonal += std::pow(g.size[a] * g.spacing[a], 2);
  diagonal = std::sqrt(diagonal);
  for (int j = 0; j < 3; ++j) {
    const Vec3 axis = M.column(j);
    const double h = g.spacing[j];
    TiltAxis t;
    t.axis = j;
    bool ok = true;
    for (const View& v : views) {
      const double up = dot(v.up, axis), ps = v.pixel_spacing;
      // An orthonormal frame, right = direction x up
      const bool frame = norm(cross(v.direction, v.up) - v.right) <= 1e-9 &&
                         std::abs(norm(v.up) - 1) <= 1e-9 &&
                         std::abs(dot(v.direction, v.up)) <= 1e-9;
      // How far, in voxels along the axis, a row strays from one plane: along a ray through
      // the volume, along the row across the image, and the rows' spacing against the
      // voxels' over the image's height
      const double drift = (std::abs(dot(v.direction, axis)) * diagonal +
                            std::abs(dot(v.right, axis)) * v.width * ps +
                            std::abs(ps * std::abs(up) - h) * v.height) /
                           h;
      const double r0 = g.index(v.pixel_center(0, 0))[j];
      if (!frame || !(drift <= kMaxDrift) || !(std::abs(r0 - std::round(r0)) <= kMaxDrift)) {
        ok = false;
        break;
      }
      t.row0.push_back(std::round(r0));
      t.row_step.push_back(up > 0 ? -1 : 1);  // a row down is -up
    }
    if (ok) return t;
  }
  return std::nullopt;
}

double tilt_series_bytes(const VolumeGeometry& g, const std::vector<View>& views,
                         const TiltAxis& tilt, const Settings& settings, int threads) {
  const PlaneGrid p = plane_grid(g, tilt, settings);
  const double C = settings.precision == Precision::single ? 8 : 16;
  double samples = 0, longest = 0;
  for (const View& v : views) {
    const LineGeometry l = line_geometry(g, p, v, settings);
    samples += static_cast<double>(l.kmax + 1);
    longest = std::max(longest, static_cast<double>(l.L));
  }
  const double W = settings.width;
  // per sample: its frequency, four index and two weight lists, density and coefficient; per
  // thread: a plane's grid, two rows and their transforms; the density's grid
  return samples * (4 + 16 * W + W * C + 8 + C) +
         threads * (static_cast<double>(p.P1) * p.P2 * C + longest * (C + C / 2 + 2)) +
         8.0 * p.P1 * p.P2;
}

template <typename T>
void tilt_series_fourier(const TransformPlan& plan, const std::vector<View>& views,
                         const std::vector<Image>& images, const TiltAxis& tilt, double slab_factor,
                         int refinements, float* out) {
  const VolumeGeometry& g = plan.geometry;
  const Settings& settings = plan.settings;
  const Kernel& kernel = plan.kernel;
  const int threads = plan.threads;
  using C = std::complex<T>;
  const PlaneGrid p = plane_grid(g, tilt, settings);
  std::vector<LineGeometry> lines;
  for (const View& v : views) lines.push_back(line_geometry(g, p, v, settings));
  Samples<T> s = make_samples<T>(p, lines, kernel);
  density_weights(g, p, views, lines, kernel, slab_factor, refinements, threads, s);

  // Plans: one row transform per period, the plane's complex inverse (run on arrays of each
  // thread's own, one thread each)
  std::map<int, std::shared_ptr<const Plan<T>>> row_plans;
  int longest = 0;
  for (const LineGeometry& l : lines) {
    longest = std::max(longest, l.L);
    if (!row_plans.count(l.L)) row_plans.emplace(l.L, fft_plan<T>(FftKind::r2c_1d, l.L));
  }
  const std::size_t plane = static_cast<std::size_t>(p.P1 * p.P2);
  const auto inverse =
      fft_plan<T>(FftKind::c2c_2d_backward, static_cast<int>(p.P2), static_cast<int>(p.P1));
  std::vector<double> inv1(p.n1), inv2(p.n2);
  for (long n = 0; n < p.n1; ++n)
    inv1[n] = 1 / kernel.spatial(static_cast<double>(n - p.c1) / p.P1);
  for (long n = 0; n < p.n2; ++n)
    inv2[n] = 1 / kernel.spatial(static_cast<double>(n - p.c2) / p.P2);
  const std::array<long, 3> stride{1, static_cast<long>(g.size[0]),
                                   static_cast<long>(g.size[0] * g.size[1])};
  const long planes = static_cast<long>(g.size[tilt.axis]);
  const auto spread =
      dispatch_width<kMaxWidth>(s.W, [](auto w) { return &spread_pair<T, decltype(w)::value>; });

  // The row of view v on plane k, or null (the image does not reach it: zero)
  const auto row_of = [&](std::size_t v, long k) -> const float* {
    const double b = (k - tilt.row0[v]) * tilt.row_step[v];
    if (b < 0 || b >= views[v].height) return nullptr;
    return images[v].pixels.data() + static_cast<std::size_t>(b) * views[v].width;
  };
  parallel_for((planes + 1) / 2, threads, [&](std::int64_t q0, std::int64_t q1) {
    FftwArray<C> grid(plane);
    FftwArray<T> ra(longest), rb(longest);
    FftwArray<C> fa(longest / 2 + 1), fb(longest / 2 + 1);
    for (std::int64_t q = q0; q < q1; ++q) {
      const long ka = 2 * q, kb = 2 * q + 1;
      std::fill(grid.data(), grid.data() + plane, C(0));
      bool any = false;
      for (std::size_t v = 0; v < views.size(); ++v) {
        const float* a = row_of(v, ka);
        const float* b = kb < planes ? row_of(v, kb) : nullptr;
        if (!a && !b) continue;
        any = true;
        const int L = lines[v].L, Wd = views[v].width;
        const auto load = [&](const float* src, FftwArray<T>& r, FftwArray<C>& f) {
          std::fill(r.data(), r.data() + L, T(0));
          if (src) std::copy(src, src + Wd, r.data());
          row_plans.at(L)->execute_r2c(r.data(), f.data(), 1);
        };
        load(a, ra, fa);
        load(b, rb, fb);
        spread(s, v, fa.data(), fb.data(), p.P1, grid.data());
      }
      if (any) inverse->execute_dft(grid.data(), grid.data(), 1);
      for (long n2 = 0; n2 < p.n2; ++n2) {
        const C* row = grid.data() + static_cast<std::size_t>((n2 - p.c2 + p.P2) % p.P2) * p.P1;
        for (long n1 = 0; n1 < p.n1; ++n1) {
          const C z = any ? row[(n1 - p.c1 + p.P1) % p.P1] : C(0);
          const double scale = inv1[n1] * inv2[n2];
          const long at = n1 * stride[p.j1] + n2 * stride[p.j2];
          out[at + ka * stride[tilt.axis]] = static_cast<float>(z.real() * scale);
          if (kb < planes) out[at + kb * stride[tilt.axis]] = static_cast<float>(z.imag() * scale);
        }
      }
    }
  });
}

#define FVR_TILT_SERIES(T)                                                                      \
  template void tilt_series_fourier<T>(const TransformPlan&, const std::vector<View>&,          \
                                       const std::vector<Image>&, const TiltAxis&, double, int, \
                                       float*);
FVR_FOR_EACH_PRECISION(FVR_TILT_SERIES)
#undef FVR_TILT_SERIES

}  // namespace fvr::detail
