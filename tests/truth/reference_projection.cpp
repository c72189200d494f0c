#include "reference_projection.h"

#include <fftw3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "util/fft.h"

namespace fvr::reference {

namespace {

constexpr int kWidth = 12;               // spreading kernel width (grid cells)
constexpr double kBeta = 2.30 * kWidth;  // exponential of semicircle for 2x oversampling

double es_kernel(double z) {
  const double t = 2 * z / kWidth;
  return std::abs(t) < 1 ? std::exp(kBeta * (std::sqrt(1 - t * t) - 1)) : 0;
}

// Fourier transform of the kernel at nu (cycles per cell) by the composite Simpson rule.
double es_transform(double nu) {
  const int n = 4000;
  const double h = static_cast<double>(kWidth) / n;
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    const double z = -0.5 * kWidth + i * h;
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sum += w * es_kernel(z) * std::cos(2 * std::numbers::pi * nu * z);
  }
  return sum * h / 3;
}

struct Geometry {
  long L = 0;   // period of the image lattice (pixels)
  long Mf = 0;  // fine spreading grid, 2L
};

// The period: copies of the volume's projected support, shifted by it, stay at least
// (factor - 1) times the volume's largest side away from the image.
Geometry geometry(const Volume& v, const View& view, double factor) {
  const double ps = view.pixel_spacing;
  double side = 0;
  for (int a = 0; a < 3; ++a) side = std::max(side, static_cast<double>(v.size[a]) * v.spacing[a]);
  double need = factor * side / ps;
  for (const auto& [e, size] : {std::pair{view.right, view.width}, {-view.up, view.height}}) {
    double half = 0;
    for (int a = 0; a < 3; ++a)
      half += 0.5 * v.size[a] * v.spacing[a] * std::abs(dot(e, v.direction.column(a)));
    const double c = dot(e, v.center() - view.pixel_center(0, 0)) / ps;
    const double margin = (factor - 1) * side / ps;
    need = std::max({need, size - 0.5 - (c - half / ps) + margin, c + half / ps + 0.5 + margin});
  }
  Geometry g;
  g.L = static_cast<long>(fft_size(static_cast<std::int64_t>(std::ceil(need))));
  g.Mf = 2 * g.L;
  return g;
}

}  // namespace

double reference_bytes(const Volume& volume, const View& view, double period_factor) {
  // The spreading grids (one per thread and the sum), the folded lattice
  const Geometry g = geometry(volume, view, period_factor);
  const int threads = std::min(hardware_threads(), 2);
  return (threads + 1.0) * g.Mf * g.Mf * 8 + 16.0 * g.L * g.L;
}

Image band_limited_projection(const Volume& v, const View& view, double period_factor,
                              int threads) {
  const Geometry g = geometry(v, view, period_factor);
  const long L = g.L, Mf = g.Mf;
  const double ps = view.pixel_spacing, h = ps / 2;  // fine cell: half a pixel
  const Vec3 e1 = view.right, e2 = -view.up, p00 = view.pixel_center(0, 0);
  threads = std::min(threads > 0 ? threads : hardware_threads(), 2);

  // Spread the voxels at their image-plane positions (fine-grid units, periodic in Mf)
  std::vector<std::vector<double>> grids(threads);
  parallel_for(threads, threads, [&](std::int64_t t0, std::int64_t t1) {
    for (std::int64_t t = t0; t < t1; ++t) {
      std::vector<double>& grid = grids[t];
      grid.assign(static_cast<std::size_t>(Mf) * Mf, 0.0);
      const long z0 = v.size[2] * t / threads, z1 = v.size[2] * (t + 1) / threads;
      double w1[kWidth], w2[kWidth];
      for (long k = z0; k < z1; ++k)
        for (long j = 0; j < v.size[1]; ++j)
          for (long i = 0; i < v.size[0]; ++i) {
            const double f = v.at(i, j, k);
            if (f == 0) continue;
            const Vec3 r =
                v.world({static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)}) -
                p00;
            const double u = dot(r, e1) / h, w = dot(r, e2) / h;
            const long m1 = static_cast<long>(std::ceil(u - 0.5 * kWidth));
            const long m2 = static_cast<long>(std::ceil(w - 0.5 * kWidth));
            for (int q = 0; q < kWidth; ++q) {
              w1[q] = es_kernel(u - (m1 + q));
              w2[q] = es_kernel(w - (m2 + q));
            }
            for (int q2 = 0; q2 < kWidth; ++q2) {
              const long y = ((m2 + q2) % Mf + Mf) % Mf;
              double* rowp = grid.data() + y * Mf;
              const double fw = f * w2[q2];
              for (int q1 = 0; q1 < kWidth; ++q1) rowp[((m1 + q1) % Mf + Mf) % Mf] += fw * w1[q1];
            }
          }
    }
  });
  for (int t = 1; t < threads; ++t)
    for (std::size_t i = 0; i < grids[0].size(); ++i) grids[0][i] += grids[t][i];
  grids.resize(1);

  // Forward 2-D FFT of the fine grid: c(k) = G(k) / (phi^(k1/Mf) phi^(k2/Mf))
  const long half = Mf / 2 + 1;
  std::vector<std::complex<double>> G(static_cast<std::size_t>(Mf) * half);
  {
    const detail::Plan<double> plan("the reference's spreading grid", [&] {
      return fftw_plan_dft_r2c_2d(static_cast<int>(Mf), static_cast<int>(Mf), grids[0].data(),
                                  reinterpret_cast<fftw_complex*>(G.data()), FFTW_ESTIMATE);
    });
    plan.execute(threads);
  }
  grids.clear();
  std::vector<double> deconv(L / 2 + 1);
  for (long k = 0; k <= L / 2; ++k) deconv[k] = 1 / es_transform(static_cast<double>(k) / Mf);
  const auto c_at = [&](long k1, long k2) {  // |k1|, |k2| <= L/2
    const bool flip = k1 < 0;
    const long a = flip ? -k1 : k1, b = flip ? -k2 : k2;
    std::complex<double> c = G[static_cast<std::size_t>((b % Mf + Mf) % Mf) * half + a];
    if (flip) c = std::conj(c);
    return c * deconv[std::abs(k1)] * deconv[std::abs(k2)];
  };

  // Cut to the Nyquist box and the image's Nyquist square, fold onto the L x L lattice
  const double d = 1.0 / (L * ps);
  const Mat3 Dt = v.direction.transposed();
  const Vec3 s1 = Dt * (d * e1), s2 = Dt * (d * e2);
  std::vector<std::complex<double>> A(static_cast<std::size_t>(L) * L, 0.0);
  for (long k2 = -L / 2; k2 <= L / 2; ++k2)
    for (long k1 = -L / 2; k1 <= L / 2; ++k1) {
      double w = (std::abs(k1) == L / 2 ? 0.5 : 1) * (std::abs(k2) == L / 2 ? 0.5 : 1);
      bool inside = true;
      for (int a = 0; a < 3 && inside; ++a) {
        const double kappa = (k1 * s1[a] + k2 * s2[a]) * v.spacing[a];
        const double excess = std::abs(kappa) - 0.5;
        if (excess > 1e-9)
          inside = false;
        else if (excess > -1e-9)
          w *= 0.5;
      }
      if (!inside) continue;
      A[static_cast<std::size_t>((k2 + L) % L) * L + (k1 + L) % L] += w * c_at(k1, k2);
    }
  G.clear();
  G.shrink_to_fit();

  // Inverse 2-D DFT at the pixels: P(a, b) = d^2 v_vox sum_k w_k c(k) exp(2 pi i (k1 a + k2 b) / L)
  {
    const detail::Plan<double> plan("the reference's inverse transform", [&] {
      return fftw_plan_dft_2d(
          static_cast<int>(L), static_cast<int>(L), reinterpret_cast<fftw_complex*>(A.data()),
          reinterpret_cast<fftw_complex*>(A.data()), FFTW_BACKWARD, FFTW_ESTIMATE);
    });
    plan.execute(threads);
  }
  const Mat3& D = v.direction;
  const double vvox = std::abs(dot(D.column(0), cross(D.column(1), D.column(2)))) * v.spacing.x *
                      v.spacing.y * v.spacing.z;
  Image img(view.width, view.height, ps);
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a)
      img.at(a, b) =
          static_cast<float>(d * d * vvox * A[static_cast<std::size_t>(b) * L + a].real());
  return img;
}

double relative_error(const Image& a, const Image& b) {
  if (a.pixels.size() != b.pixels.size()) throw std::invalid_argument("image sizes differ");
  double diff = 0, peak = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    diff = std::max(diff, std::abs(static_cast<double>(a.pixels[i]) - b.pixels[i]));
    peak = std::max(peak, std::abs(static_cast<double>(b.pixels[i])));
  }
  return peak > 0 ? diff / peak : diff;
}

}  // namespace fvr::reference
