#include "tomography/preconditioner.h"

#include <algorithm>
#include <cmath>
#include <complex>

#include "fvr/threads.h"
#include "tomography/plane_ridge.h"
#include "util/check.h"

namespace fvr::detail {

namespace {

// One view's plane in index frequencies m (cycles per grid period): d . k = f . m with
// f = (D S)^-1 d / n, D the grid's axes and S its spacings; its thickness L the longest ray
// through the grid along d, 1 / max_a |f_a|, so that the ridge is never thinner than a sample.
struct Ridge {
  Vec3 f;
  double thickness;
};

// Adds the ridges along the row (y, z) of the half spectrum, m_x = 0 .. row.size() - 1.
void add_ridges(const std::vector<Ridge>& ridges, double my, double mz, std::vector<double>& row) {
  for (const Ridge& r : ridges)
    add_plane_ridge(row.data(), static_cast<long>(row.size()), r.f.x, r.f.y * my + r.f.z * mz,
                    r.thickness);
}

}  // namespace

double Preconditioner::bytes(const VolumeGeometry& g) {
  const double half = (g.size[0] / 2 + 1.0) * g.size[1] * g.size[2];
  return half * (2 * sizeof(double) + sizeof(float));
}

Preconditioner::Preconditioner(const VolumeGeometry& g, const std::vector<View>& views, int threads)
    : n_{g.size[0], g.size[1], g.size[2]}, threads_(threads) {
  const long hx = n_[0] / 2 + 1;
  Mat3 ds;
  for (int a = 0; a < 3; ++a)
    for (int r = 0; r < 3; ++r) ds.m[r][a] = g.direction.m[r][a] * g.spacing[a];
  const Mat3 inv = inverse(ds);
  std::vector<Ridge> ridges;
  double origin = 0;
  for (const View& v : views) {
    const Vec3 step = inv * v.direction;  // grid indices per unit length along the ray
    const Vec3 f{step.x / n_[0], step.y / n_[1], step.z / n_[2]};
    const double top = std::max({std::abs(f.x), std::abs(f.y), std::abs(f.z)});
    ridges.push_back({f, 1 / top});
    origin += 1 / top;
  }
  const double floor = 0.01 * origin, scale = 1.0 / (static_cast<double>(n_[0]) * n_[1] * n_[2]);
  symbol_.assign(static_cast<std::size_t>(hx * n_[1] * n_[2]), 0.f);
  // Signed index frequencies; a Nyquist index (n even, i = n / 2) stands for +n/2 and -n/2
  const auto frequencies = [](long i, long n) {
    const double m = static_cast<double>(i <= n / 2 ? i : i - n);
    return 2 * i == n ? std::vector<double>{m, -m} : std::vector<double>{m};
  };
  parallel_for(n_[1] * n_[2], threads, [&](std::int64_t r0, std::int64_t r1) {
    std::vector<double> row(static_cast<std::size_t>(hx)), sum(static_cast<std::size_t>(hx));
    for (long r = r0; r < r1; ++r) {
      const long y = r % n_[1], z = r / n_[1];
      const auto ys = frequencies(y, n_[1]), zs = frequencies(z, n_[2]);
      std::fill(sum.begin(), sum.end(), 0.0);
      for (double my : ys)
        for (double mz : zs) {
          std::fill(row.begin(), row.end(), 0.0);
          add_ridges(ridges, my, mz, row);
          for (long x = 0; x < hx; ++x) sum[x] += row[x];
        }
      float* s = symbol_.data() + r * hx;
      const double aliases = static_cast<double>(ys.size() * zs.size());
      for (long x = 0; x < hx; ++x) s[x] = static_cast<float>(scale / (sum[x] / aliases + floor));
    }
  });
  // The plane m_x = n_x / 2 (n_x even) holds both (n_x/2, m_y, m_z) and its alias
  // (-n_x/2, m_y, m_z) = conj of (n_x/2, -m_y, -m_z): the two averaged
  if (n_[0] % 2 == 0 && n_[0] > 0)
    for (long z = 0; z < n_[2]; ++z)
      for (long y = 0; y < n_[1]; ++y) {
        const long y2 = (n_[1] - y) % n_[1], z2 = (n_[2] - z) % n_[2];
        if (z2 * n_[1] + y2 <= z * n_[1] + y) continue;  // each pair once
        float& a = symbol_[static_cast<std::size_t>((z * n_[1] + y) * hx + hx - 1)];
        float& b = symbol_[static_cast<std::size_t>((z2 * n_[1] + y2) * hx + hx - 1)];
        a = b = 2 / (1 / a + 1 / b);  // the densities averaged
      }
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

double Preconditioner::symbol(long x, long y, long z) const {
  const long hx = n_[0] / 2 + 1;
  return symbol_[static_cast<std::size_t>((z * n_[1] + y) * hx + x)];
}

void Preconditioner::apply(const std::vector<double>& in, std::vector<double>& out) {
  const long hx = n_[0] / 2 + 1, rows = n_[1] * n_[2];
  FVR_CHECK(in.size() == static_cast<std::size_t>(rows * n_[0]) && out.size() == in.size(),
            "the preconditioner's vectors have " << in.size() << " and " << out.size()
                                                 << " values for " << rows * n_[0] << " voxels");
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
