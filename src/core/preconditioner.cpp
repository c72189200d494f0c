#include "preconditioner.h"

#include <algorithm>
#include <cmath>

#include "fvr/threads.h"

namespace fvr::detail {

double PlaneDensityPreconditioner::bytes(const VolumeGeometry& g) {
  const double half = (g.size[0] / 2 + 1.0) * g.size[1] * g.size[2];
  return half * (2 * sizeof(double) + sizeof(float));
}

PlaneDensityPreconditioner::PlaneDensityPreconditioner(const VolumeGeometry& g,
                                                       const std::vector<View>& views, int threads)
    : n_{g.size[0], g.size[1], g.size[2]}, threads_(threads) {
  const long hx = n_[0] / 2 + 1;
  // View u's plane in index frequencies m (cycles per grid period): d_u . k = sum_a c_a m_a with
  // c = L_u (D S)^-1 d_u / n (D the axes, S the spacings), so the ridge is |c . m| < 1
  Mat3 ds;
  for (int a = 0; a < 3; ++a)
    for (int r = 0; r < 3; ++r) ds.m[r][a] = g.direction.m[r][a] * g.spacing[a];
  const Mat3 inv = inverse(ds);
  std::vector<Vec3> c;
  for (const View& v : views) {
    double extent = 0;
    for (int a = 0; a < 3; ++a)
      extent += std::abs(dot(v.direction, ds.column(a))) * static_cast<double>(n_[a]);
    const Vec3 idx = inv * v.direction;
    c.push_back(Vec3{idx.x / n_[0], idx.y / n_[1], idx.z / n_[2]} * extent);
  }
  const double floor = 0.01 * static_cast<double>(views.size());
  const double scale = 1.0 / (static_cast<double>(n_[0]) * n_[1] * n_[2]);
  symbol_.assign(static_cast<std::size_t>(hx * n_[1] * n_[2]), 0.f);
  const auto signed_index = [](long i, long n) {
    return static_cast<double>(i <= n / 2 ? i : i - n);
  };
  parallel_for(n_[2], threads, [&](std::int64_t z0, std::int64_t z1) {
    std::vector<double> density(static_cast<std::size_t>(hx));
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < n_[1]; ++y) {
        std::fill(density.begin(), density.end(), 0.0);
        const double my = signed_index(y, n_[1]), mz = signed_index(z, n_[2]);
        for (const Vec3& cu : c) {
          // The ridge along the row: |cu.x m_x + rest| < 1 for m_x in [lo, hi]
          const double rest = cu.y * my + cu.z * mz;
          double lo = 0, hi = static_cast<double>(hx - 1);
          if (cu.x != 0) {  // clamped as doubles: a nearly axial plane's bounds are huge
            const double a = (-1 - rest) / cu.x, b = (1 - rest) / cu.x;
            lo = std::max(lo, std::ceil(std::min(a, b)));
            hi = std::min(hi, std::floor(std::max(a, b)));
          }
          if (lo > hi) continue;
          for (long x = static_cast<long>(lo); x <= static_cast<long>(hi); ++x)
            density[x] += std::max(0.0, 1 - std::abs(cu.x * static_cast<double>(x) + rest));
        }
        float* s = symbol_.data() + (z * n_[1] + y) * hx;
        for (long x = 0; x < hx; ++x) s[x] = static_cast<float>(scale / (density[x] + floor));
      }
  });
  buffer_ = FftwArray<double>(static_cast<std::size_t>(2 * hx * n_[1] * n_[2]));
  const int n[3] = {static_cast<int>(n_[2]), static_cast<int>(n_[1]), static_cast<int>(n_[0])};
  const int real[3] = {n[0], n[1], static_cast<int>(2 * hx)};
  const int cplx[3] = {n[0], n[1], static_cast<int>(hx)};
  auto* spectrum = reinterpret_cast<std::complex<double>*>(buffer_.data());
  forward_ = Plan<double>("the preconditioner's transform", [&] {
    return Fftw<double>::r2c_3d_inplace(n, real, cplx, buffer_.data(), spectrum);
  });
  backward_ = Plan<double>("the preconditioner's inverse transform", [&] {
    return Fftw<double>::c2r_3d_inplace(n, cplx, real, spectrum, buffer_.data());
  });
}

void PlaneDensityPreconditioner::apply(const std::vector<double>& in,
                                       std::vector<double>& out) const {
  const long hx = n_[0] / 2 + 1, rows = n_[1] * n_[2];
  double* buf = buffer_.data();
  parallel_for(rows, threads_, [&](std::int64_t r0, std::int64_t r1) {
    for (long r = r0; r < r1; ++r) std::copy_n(in.data() + r * n_[0], n_[0], buf + r * 2 * hx);
  });
  forward_.execute(threads_);
  auto* spectrum = reinterpret_cast<std::complex<double>*>(buf);
  parallel_for(rows, threads_, [&](std::int64_t r0, std::int64_t r1) {
    for (long i = r0 * hx; i < r1 * hx; ++i) spectrum[i] *= static_cast<double>(symbol_[i]);
  });
  backward_.execute(threads_);
  parallel_for(rows, threads_, [&](std::int64_t r0, std::int64_t r1) {
    for (long r = r0; r < r1; ++r) std::copy_n(buf + r * 2 * hx, n_[0], out.data() + r * n_[0]);
  });
}

}  // namespace fvr::detail
