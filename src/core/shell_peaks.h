// The largest stored magnitudes of a spectrum by shell of index-frequency radius: what bounds
// the samples on any slice's boundary before the slice is resampled (period.h). Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>

namespace fvr::detail {

// Shells of the radius r(m) = |(m_x / M_x, m_y / M_y, m_z / M_z)| (m_a the signed index, so
// r <= sqrt(3) / 2), the largest |G|^2 in each, and |the interpolated sample at frequency 0|.
// Made once per spectrum; a distributed one combines its slabs' with a maximum (and a sum of
// their parts of the sample at 0).
struct ShellPeaks {
  static constexpr int kShells = 64;
  static constexpr double kOuter = 0.86602540378443865;  // sqrt(3) / 2
  std::array<double, kShells> peak2{};  // shell b: r in [b, b + 1) kOuter / kShells
  double dc = 0;

  static int shell(double r) {
    return std::clamp(static_cast<int>(r / kOuter * kShells), 0, kShells - 1);
  }
  // Largest |G| of the samples at radius >= r.
  double beyond(double r) const {
    double m = 0;
    for (int b = shell(std::max(r, 0.0)); b < kShells; ++b) m = std::max(m, peak2[b]);
    return std::sqrt(m);
  }
  void merge(const ShellPeaks& o) {
    for (int b = 0; b < kShells; ++b) peak2[b] = std::max(peak2[b], o.peak2[b]);
  }
  // Samples m_x = 0 .. count - 1 (m_x <= M_x / 2) of a row whose y and z give r_yz^2:
  // norm2(x) = |G|^2. The radius grows with x, so each shell is one run of the row; a sample
  // is counted in the shell its radius gives (shell), so never in one inside its own.
  template <typename Norm>
  void add_row(double r_yz2, long Mx, long count, Norm norm2) {
    const auto radius = [&](long x) {
      const double u = static_cast<double>(x) / static_cast<double>(Mx);
      return std::sqrt(u * u + r_yz2);
    };
    for (long x = 0; x < count;) {
      const int b = shell(radius(x));
      long end = count;
      if (b + 1 < kShells) {
        const double edge = (b + 1) * kOuter / kShells, e2 = edge * edge - r_yz2;
        end = std::clamp(
            static_cast<long>(std::ceil(static_cast<double>(Mx) * std::sqrt(std::max(e2, 0.0)))),
            x + 1, count);
        while (end > x + 1 && shell(radius(end - 1)) != b) --end;
      }
      double m = 0;
      for (long i = x; i < end; ++i) m = std::max(m, static_cast<double>(norm2(i)));
      peak2[b] = std::max(peak2[b], m);
      x = end;
    }
  }
};

// The signed index's share of the radius along one axis: min(m, M - m) / M for m in [0, M).
inline double axis_radius(long m, long M) {
  return static_cast<double>(std::min(m, M - m)) / static_cast<double>(M);
}

}  // namespace fvr::detail
