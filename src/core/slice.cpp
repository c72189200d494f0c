// Central-slice resampling: sample the spectrum on the plane perpendicular to the view, then
// inverse 2-D transform it into the projection (Fourier projection-slice theorem).
#include <cmath>
#include <numbers>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "spectrum_grid.h"

namespace fvr::detail {

namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

// The 2-D frequency grid of one view: frequencies k_i / (L_i ps) along the image axes
// e1 = right, e2 = -up (so that increasing k2 goes down the rows).
struct SliceGrid {
  int L1 = 0, L2 = 0;  // transform size (the image's period, in pixels)
  Vec3 step1, step2;   // index-frequency (cycles per voxel) per unit k1, k2
  std::vector<std::complex<double>> phase1, phase2;  // centring phase per k1, per row
  double scale = 1;                                  // voxel volume x frequency cell
  std::array<bool, 3> halve_face{};                  // Nyquist faces sampled twice on this grid
};

int period(double lo, double hi, int size) {
  // Copies of the projection's support [lo, hi] (pixels) shifted by the period must miss the
  // image [-0.5, size - 0.5] with a margin, and the period is at least twice the extent.
  const double margin = 2;
  const double need = std::max(
      {static_cast<double>(size), 2 * (hi - lo), size - 0.5 - lo + margin, hi + 0.5 + margin});
  return static_cast<int>(fft_size(static_cast<std::int64_t>(std::ceil(need - 1e-9))));
}

Mat3 inverse_transpose(const Mat3& a) {
  // Columns of the inverse transpose are the dual basis of a's columns.
  const Vec3 c0 = a.column(0), c1 = a.column(1), c2 = a.column(2);
  const double det = dot(c0, cross(c1, c2));
  const Vec3 d0 = (1 / det) * cross(c1, c2), d1 = (1 / det) * cross(c2, c0),
             d2 = (1 / det) * cross(c0, c1);
  Mat3 r;
  for (int i = 0; i < 3; ++i) {
    r.m[i][0] = d0[i];
    r.m[i][1] = d1[i];
    r.m[i][2] = d2[i];
  }
  return r;
}

SliceGrid make_slice_grid(const VolumeGeometry& geom, const std::array<long, 3>& centre,
                          const View& view) {
  SliceGrid s;
  const double ps = view.pixel_spacing;
  const Vec3 e1 = view.right, e2 = -view.up;
  const Vec3 origin_pixel = view.pixel_center(0, 0);

  // Period of the transform along each image axis
  const Vec3 box_centre = geom.center();
  const auto axis_period = [&](Vec3 e, int size) {
    const double c = dot(e, box_centre - origin_pixel) / ps;
    const double h = geom.projected_half_extent(e) / ps;
    return period(c - h, c + h, size);
  };
  s.L1 = axis_period(e1, view.width);
  s.L2 = axis_period(e2, view.height);
  const double d1 = 1.0 / (s.L1 * ps), d2 = 1.0 / (s.L2 * ps);

  // World frequency eta maps to index frequency kappa = diag(spacing) D^T eta
  const auto to_index = [&](Vec3 eta) {
    const Vec3 t = geom.direction.transposed() * eta;
    return Vec3{t.x * geom.spacing.x, t.y * geom.spacing.y, t.z * geom.spacing.z};
  };
  s.step1 = to_index(d1 * e1);
  s.step2 = to_index(d2 * e2);

  // Phase that moves the transform's origin from the centre voxel to pixel (0, 0)
  const Vec3 r =
      origin_pixel - geom.world({static_cast<double>(centre[0]), static_cast<double>(centre[1]),
                                 static_cast<double>(centre[2])});
  s.phase1.resize(s.L1 / 2 + 1);
  for (int k = 0; k <= s.L1 / 2; ++k) s.phase1[k] = std::polar(1.0, kTwoPi * k * d1 * dot(e1, r));
  s.phase2.resize(s.L2);
  for (int j = 0; j < s.L2; ++j) {
    const int k = j < s.L2 / 2 ? j : j - s.L2;
    s.phase2[j] = std::polar(1.0, kTwoPi * k * d2 * dot(e2, r));
  }
  const Mat3& D = geom.direction;
  const double det = std::abs(dot(D.column(0), cross(D.column(1), D.column(2))));
  s.scale = det * geom.spacing.x * geom.spacing.y * geom.spacing.z * d1 * d2;

  // A Nyquist face of the volume whose opposite face is another bin of this grid: both
  // samples stand for the same frequency, so each is counted half.
  const Mat3 dual = inverse_transpose(D);
  for (int a = 0; a < 3; ++a) {
    const Vec3 eta = (1.0 / geom.spacing[a]) * dual.column(a);  // kappa_a += 1
    if (std::abs(dot(eta, view.direction)) > 1e-6 * norm(eta)) continue;
    const double p1 = dot(eta, e1) / d1, p2 = dot(eta, e2) / d2;
    const auto is_int = [](double p) { return std::abs(p - std::round(p)) < 1e-6; };
    if (!is_int(p1) || !is_int(p2)) continue;
    const long q1 = std::lround(p1), q2 = std::lround(p2);
    s.halve_face[a] = !(q1 % s.L1 == 0 && q2 % s.L2 == 0);
  }
  return s;
}

// Range of k1 in [0, kmax] for which base + k1 step stays inside the Nyquist box |kappa| <= 1/2.
std::pair<long, long> inside_box(Vec3 base, Vec3 step, long kmax) {
  double lo = 0, hi = static_cast<double>(kmax);
  const double lim = 0.5 + 1e-6;  // faces hit to the precision of the geometry
  for (int a = 0; a < 3; ++a) {
    if (step[a] == 0) {
      if (std::abs(base[a]) > lim) return {1, 0};
      continue;
    }
    double t0 = (-lim - base[a]) / step[a], t1 = (lim - base[a]) / step[a];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
  }
  return {static_cast<long>(std::ceil(lo)), static_cast<long>(std::floor(hi))};
}

// Kernel-weighted sum of the grid around index-frequency kappa (kappa_x >= 0).
template <typename T>
std::complex<T> interpolate(const SpectrumGrid<T>& G, const Kernel& kernel, Vec3 kappa) {
  const int w = kernel.width();
  double wx[16], wy[16], wz[16];
  const long mx = kernel.taps(kappa.x * G.padded[0], wx);
  const long my = kernel.taps(kappa.y * G.padded[1], wy);
  const long mz = kernel.taps(kappa.z * G.padded[2], wz);
  long iy[16], iz[16];
  for (int t = 0; t < w; ++t) {
    iy[t] = ((my + t) % G.padded[1] + G.padded[1]) % G.padded[1];
    iz[t] = ((mz + t) % G.padded[2] + G.padded[2]) % G.padded[2];
  }
  T wxt[16];
  for (int t = 0; t < w; ++t) wxt[t] = static_cast<T>(wx[t]);
  std::complex<T> sum_z(0);
  for (int tz = 0; tz < w; ++tz) {
    std::complex<T> sum_y(0);
    for (int ty = 0; ty < w; ++ty) {
      const std::complex<T>* p = G.at(mx, iy[ty], iz[tz]);
      std::complex<T> sum_x(0);
      for (int tx = 0; tx < w; ++tx) sum_x += wxt[tx] * p[tx];
      sum_y += static_cast<T>(wy[ty]) * sum_x;
    }
    sum_z += static_cast<T>(wz[tz]) * sum_y;
  }
  return sum_z;
}

template <typename T>
typename Fftw<T>::plan c2r_plan(const SpectrumGrid<T>& G, int L1, int L2, int threads) {
  std::lock_guard lock(G.plan_mutex);
  auto it = G.c2r_plans.find({L2, L1});
  if (it != G.c2r_plans.end()) return it->second;
  FftwArray<std::complex<T>> in(static_cast<std::size_t>(L2) * (L1 / 2 + 1));
  FftwArray<T> out(static_cast<std::size_t>(L2) * L1);
  std::lock_guard planner(fftw_planner_mutex());
  Fftw<T>::plan_with_nthreads(threads);
  auto plan = Fftw<T>::c2r_2d(L2, L1, in.data(), out.data());
  if (!plan) throw Error("FFTW could not plan the 2-D transform");
  G.c2r_plans[{L2, L1}] = plan;
  return plan;
}

}  // namespace

template <typename T>
Image project_view(const SpectrumGrid<T>& G, const Kernel& kernel, const VolumeGeometry& geom,
                   const View& view, int threads, std::size_t memory_limit) {
  // Check the request
  if (view.width <= 0 || view.height <= 0) throw UsageError("image size must be at least 1x1");
  if (!(view.pixel_spacing > 0) || !std::isfinite(view.pixel_spacing))
    throw UsageError("pixel spacing must be positive");
  const double image_bytes = static_cast<double>(view.width) * view.height * sizeof(float);
  require_memory(image_bytes * 6, memory_limit,
                 "a " + std::to_string(view.width) + "x" + std::to_string(view.height) + " image");
  const SliceGrid s = make_slice_grid(geom, G.centre, view);
  const long half = s.L1 / 2 + 1;
  require_memory(static_cast<double>(s.L2) * half * sizeof(std::complex<T>) +
                     static_cast<double>(s.L2) * s.L1 * sizeof(T) + image_bytes,
                 memory_limit, "the slice of this view");

  // Resample the central plane, row by row (k2), over the Hermitian half k1 >= 0
  FftwArray<std::complex<T>> slice(static_cast<std::size_t>(s.L2) * half);
  parallel_for(s.L2, threads, [&](std::int64_t j0, std::int64_t j1) {
    for (long j = j0; j < j1; ++j) {
      std::complex<T>* out = slice.data() + j * half;
      std::fill(out, out + half, std::complex<T>(0));
      const long k2 = j < s.L2 / 2 ? j : j - s.L2;
      const Vec3 base = static_cast<double>(k2) * s.step2;
      const auto [k1_begin, k1_end] = inside_box(base, s.step1, s.L1 / 2);
      for (long k1 = k1_begin; k1 <= k1_end; ++k1) {
        Vec3 kappa = base + static_cast<double>(k1) * s.step1;
        const bool mirrored = kappa.x < 0;
        if (mirrored) kappa = -kappa;
        std::complex<T> v = interpolate(G, kernel, kappa);
        if (mirrored) v = std::conj(v);
        double weight = s.scale;
        for (int a = 0; a < 3; ++a)
          if (s.halve_face[a] && std::abs(std::abs(kappa[a]) - 0.5) < 1e-6) weight *= 0.5;
        out[k1] = std::complex<T>(std::complex<double>(v) * s.phase1[k1] * s.phase2[j] * weight);
      }
    }
  });

  // Inverse 2-D transform and crop to the image
  FftwArray<T> plane(static_cast<std::size_t>(s.L2) * s.L1);
  Fftw<T>::execute_c2r(c2r_plan(G, s.L1, s.L2, threads), slice.data(), plane.data());
  Image img(view.width, view.height, view.pixel_spacing);
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a)
      img.at(a, b) = static_cast<float>(plane[static_cast<std::size_t>(b) * s.L1 + a]);
  return img;
}

template <typename T>
std::complex<double> transform_at(const SpectrumGrid<T>& G, const Kernel& kernel,
                                  const VolumeGeometry& geom, Vec3 eta) {
  const Vec3 t = geom.direction.transposed() * eta;
  Vec3 kappa{t.x * geom.spacing.x, t.y * geom.spacing.y, t.z * geom.spacing.z};
  for (int a = 0; a < 3; ++a)
    if (std::abs(kappa[a]) > 0.5 + 1e-6) return 0;
  const bool mirrored = kappa.x < 0;
  std::complex<double> v(interpolate(G, kernel, mirrored ? -kappa : kappa));
  if (mirrored) v = std::conj(v);
  const Mat3& D = geom.direction;
  const double volume = std::abs(dot(D.column(0), cross(D.column(1), D.column(2)))) *
                        geom.spacing.x * geom.spacing.y * geom.spacing.z;
  const Vec3 xc = geom.world({static_cast<double>(G.centre[0]), static_cast<double>(G.centre[1]),
                              static_cast<double>(G.centre[2])});
  return volume * std::polar(1.0, -kTwoPi * dot(eta, xc)) * v;
}

template std::complex<double> transform_at<float>(const SpectrumGrid<float>&, const Kernel&,
                                                  const VolumeGeometry&, Vec3);
template std::complex<double> transform_at<double>(const SpectrumGrid<double>&, const Kernel&,
                                                   const VolumeGeometry&, Vec3);
template Image project_view<float>(const SpectrumGrid<float>&, const Kernel&, const VolumeGeometry&,
                                   const View&, int, std::size_t);
template Image project_view<double>(const SpectrumGrid<double>&, const Kernel&,
                                    const VolumeGeometry&, const View&, int, std::size_t);

}  // namespace fvr::detail
