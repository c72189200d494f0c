// The Wiener term of direct Fourier reconstruction through CTFs, from two half-sets.
#include "tomography/wiener.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <mutex>

#include "fvr/geometry.h"
#include "fvr/threads.h"
#include "util/instantiate.h"

namespace fvr::detail {

double WienerTerm::at(double k) const {
  if (step == 0 || lambda.size() == 1) return lambda.front();
  const auto i = static_cast<std::size_t>(std::lround(k / step));
  return lambda[std::min(i, lambda.size() - 1)];
}

GridFrequency::GridFrequency(const VolumeGeometry& geom, const std::array<long, 3>& padded)
    : padded_(padded) {
  // eta = D^-T diag(1 / spacing) kappa
  const Mat3 dual = inverse(geom.direction).transposed();
  for (int r = 0; r < 3; ++r)
    for (int a = 0; a < 3; ++a) map_.m[r][a] = dual.m[r][a] / geom.spacing[a];
}

double GridFrequency::operator()(long x, long y, long z) const {
  const auto signed_index = [](long m, long size) {
    return static_cast<double>(m <= size / 2 ? m : m - size) / static_cast<double>(size);
  };
  return norm(map_ * Vec3{static_cast<double>(x) / padded_[0], signed_index(y, padded_[1]),
                          signed_index(z, padded_[2])});
}

template <typename T>
WienerTerm half_set_term(const SpectrumGrid<T>& Na, const SpectrumGrid<T>& Ca,
                         const SpectrumGrid<T>& Nb, const SpectrumGrid<T>& Cb,
                         const VolumeGeometry& geom, double step, int threads,
                         std::vector<double>& fsc) {
  const auto& M = Na.padded;
  const GridFrequency frequency(geom, M);
  double top = 0;
  for (int a = 0; a < 3; ++a) top += 0.25 / (geom.spacing[a] * geom.spacing[a]);
  const auto shells = static_cast<std::size_t>(std::sqrt(top) / step) + 2;
  // Per shell: sum Re(a conj b), |a|^2, |b|^2 of the half maps a = N_a / C_a, b = N_b / C_b,
  // the count and the sum of C_a + C_b; a column 0 < x < M_x / 2 stands for itself and its
  // mirror
  std::vector<double> ab(shells), aa(shells), bb(shells), n(shells), c(shells);
  std::mutex m;
  parallel_for(M[2], threads, [&](std::int64_t z0, std::int64_t z1) {
    std::vector<double> ab_(shells), aa_(shells), bb_(shells), n_(shells), c_(shells);
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < M[1]; ++y)
        for (long x = 0; x <= M[0] / 2; ++x) {
          const double ca = Ca.at(x, y, z)->real(), cb = Cb.at(x, y, z)->real();
          const auto s = static_cast<std::size_t>(std::lround(frequency(x, y, z) / step));
          if (s >= shells) continue;
          const double twice = x == 0 || x == M[0] / 2 ? 1 : 2;
          n_[s] += twice;
          c_[s] += twice * (ca + cb);
          if (!(ca > 0 && cb > 0)) continue;
          const std::complex<double> a = std::complex<double>(*Na.at(x, y, z)) / ca,
                                     b = std::complex<double>(*Nb.at(x, y, z)) / cb;
          ab_[s] += twice * (a * std::conj(b)).real();
          aa_[s] += twice * std::norm(a);
          bb_[s] += twice * std::norm(b);
        }
    const std::lock_guard<std::mutex> lock(m);
    for (std::size_t s = 0; s < shells; ++s) {
      ab[s] += ab_[s];
      aa[s] += aa_[s];
      bb[s] += bb_[s];
      n[s] += n_[s];
      c[s] += c_[s];
    }
  });
  const double inf = std::numeric_limits<double>::infinity();
  WienerTerm out{step, std::vector<double>(shells, inf)};
  fsc.assign(shells, 0);
  for (std::size_t s = 0; s < shells; ++s) {
    if (!(aa[s] > 0 && bb[s] > 0) || n[s] == 0) continue;
    const double f = std::min(ab[s] / std::sqrt(aa[s] * bb[s]), 1.0);
    fsc[s] = f;
    if (f > 0) out.lambda[s] = c[s] / n[s] * (1 - f) / (2 * f);
  }
  return out;
}

#define FVR_WIENER(T)                                                               \
  template WienerTerm half_set_term(const SpectrumGrid<T>&, const SpectrumGrid<T>&, \
                                    const SpectrumGrid<T>&, const SpectrumGrid<T>&, \
                                    const VolumeGeometry&, double, int, std::vector<double>&);
FVR_FOR_EACH_PRECISION(FVR_WIENER)
#undef FVR_WIENER

}  // namespace fvr::detail
