// The resampler's adjoint: slice samples listed as the forward forms them, spread onto the half
// spectrum with the same tap polynomials, ghost columns folded back.
#include "spread.h"

#include <algorithm>
#include <cmath>

#include "fvr/threads.h"
#include "gather.h"
#include "taps.h"
#include "width_dispatch.h"

namespace fvr::detail {

std::vector<SliceSample> slice_sample_list(const SliceGrid& s) {
  std::vector<SliceSample> out;
  const long half = s.L1 / 2 + 1;
  const auto line = [&](long j, long k2, std::complex<double> row_phase, double weight) {
    const Vec3 base = static_cast<double>(k2) * s.step2;
    auto [b, e] = inside_box(base, s.step1, s.L1 / 2);
    e = std::abs(k2) > s.k2_limit ? -1 : std::min(e, s.k1_limit);
    b = std::max(b, 0L);
    const std::complex<double> row_factor = row_phase * (s.scale * weight);
    for (long k1 = b; k1 <= e; ++k1) {
      SliceSample q;
      q.kappa = base + static_cast<double>(k1) * s.step1;
      q.mirrored = q.kappa.x < 0;
      if (q.mirrored) q.kappa = -q.kappa;
      q.k1 = static_cast<int>(k1);
      q.k2 = static_cast<int>(k2);
      q.index = static_cast<std::size_t>(j * half + k1);
      const double face = face_weight(s, q.kappa);
      q.factor = row_factor * s.phase1[k1] * face;
      q.weight = weight * face;
      // A half-slice sample and its mirror are two samples of the whole spectrum; the k1 = 0
      // line holds both of each pair already, the k1 = L1/2 line (the trapezoid's edge) half.
      q.density = weight * face * (k1 == 0 || k1 == s.L1 / 2 ? 0.5 : 1.0);
      out.push_back(q);
    }
  };
  for (long j = 0; j < s.L2; ++j) {
    if (j != s.L2 / 2) {
      line(j, j < s.L2 / 2 ? j : j - s.L2, s.phase2[j], 1);
    } else {
      line(j, -s.L2 / 2, s.phase2[j], 0.5);
      line(j, s.L2 / 2, std::conj(s.phase2[j]), 0.5);
    }
  }
  return out;
}

namespace {

template <typename T>
using SpreadFn = void (*)(SpectrumGrid<T>&, const TapTables<T>&, const SliceSample*,
                          const std::complex<T>*, std::size_t, long, long);

template <int W, typename T>
void spread_w(SpectrumGrid<T>& G, const TapTables<T>& taps, const SliceSample* samples,
              const std::complex<T>* values, std::size_t count, long z0, long z1) {
  constexpr int WP = padded_width(W);
  const long My = G.padded[1], Mz = G.padded[2];
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3 kappa = samples[i].kappa;
    long mz;
    const auto wz = tap_weights<W, WP>(taps.yz.data(), taps.degree, kappa.z * Mz, mz);
    long iz[W];
    wrapped<W>(mz < 0 ? mz + Mz : mz, Mz, iz);
    bool any = false;
    for (int t = 0; t < W; ++t) any |= iz[t] >= z0 && iz[t] < z1;
    if (!any) continue;
    long mx, my;
    const auto wx = tap_weights<W, WP>(taps.yz.data(), taps.degree, kappa.x * G.padded[0], mx);
    const auto wy = tap_weights<W, WP>(taps.yz.data(), taps.degree, kappa.y * My, my);
    long iy[W];
    wrapped<W>(my < 0 ? my + My : my, My, iy);
    const std::complex<T> v = values[i];
    for (int tz = 0; tz < W; ++tz) {
      if (iz[tz] < z0 || iz[tz] >= z1) continue;
      for (int ty = 0; ty < W; ++ty) {
        const T w = wz[tz] * wy[ty];
        const T re = w * v.real(), im = w * v.imag();
        T* p = reinterpret_cast<T*>(G.at(mx, iy[ty], iz[tz]));
        for (int tx = 0; tx < W; ++tx) {
          p[2 * tx] += wx[tx] * re;
          p[2 * tx + 1] += wx[tx] * im;
        }
      }
    }
  }
}

template <typename T>
SpreadFn<T> spread_function(int width) {
  return dispatch_width<kMaxWidth>(width,
                                   [](auto w) -> SpreadFn<T> { return &spread_w<w.value, T>; });
}

}  // namespace

template <typename T>
void spread(SpectrumGrid<T>& grid, const Kernel& kernel, const std::vector<SliceSample>& samples,
            const std::complex<T>* values, long z0, long z1) {
  const TapTables<T> taps(kernel);
  spread_function<T>(kernel.width())(grid, taps, samples.data(), values, samples.size(), z0, z1);
}

template <typename T>
void gather(const SpectrumGrid<T>& grid, const Kernel& kernel,
            const std::vector<SliceSample>& samples, std::complex<T>* out) {
  const TapTables<T> taps(kernel);
  using Fn = std::complex<T> (*)(const SpectrumGrid<T>&, const TapTables<T>&, Vec3);
  const Fn fn = dispatch_width<kMaxWidth>(kernel.width(), [](auto w) -> Fn {
    return [](const SpectrumGrid<T>& g, const TapTables<T>& t, Vec3 k) {
      return interpolate_w<decltype(w)::value>(g, t, k);
    };
  });
  for (std::size_t i = 0; i < samples.size(); ++i) out[i] = fn(grid, taps, samples[i].kappa);
}

template <typename T>
void fold_ghosts(SpectrumGrid<T>& G, int threads, bool conjugate) {
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2];
  const auto c = [conjugate](std::complex<T> v) { return conjugate ? std::conj(v) : v; };
  // Row (y, z)'s ghosts copy row (-y, -z): each row is the target of exactly one other row
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        const long ym = (My - y) % My, zm = (Mz - z) % Mz;
        std::complex<T>* mirror = G.at(0, ym, zm);
        std::complex<T>* row = G.at(0, y, z);
        for (long x = 1; x <= G.ghost; ++x) {
          mirror[x] += c(row[-x]);
          mirror[Mx / 2 - x] += c(row[Mx / 2 + x]);
        }
      }
  });
}

template <typename T>
void fill_ghosts(SpectrumGrid<T>& G, int threads) {
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2];
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        const long ym = (My - y) % My, zm = (Mz - z) % Mz;
        const std::complex<T>* mirror = G.at(0, ym, zm);
        std::complex<T>* row = G.at(0, y, z);
        for (long x = 1; x <= G.ghost; ++x) {
          row[-x] = std::conj(mirror[x]);
          row[Mx / 2 + x] = std::conj(mirror[Mx / 2 - x]);
        }
      }
  });
}

template void spread<float>(SpectrumGrid<float>&, const Kernel&, const std::vector<SliceSample>&,
                            const std::complex<float>*, long, long);
template void spread<double>(SpectrumGrid<double>&, const Kernel&, const std::vector<SliceSample>&,
                             const std::complex<double>*, long, long);
template void gather<float>(const SpectrumGrid<float>&, const Kernel&,
                            const std::vector<SliceSample>&, std::complex<float>*);
template void gather<double>(const SpectrumGrid<double>&, const Kernel&,
                             const std::vector<SliceSample>&, std::complex<double>*);
template void fold_ghosts<float>(SpectrumGrid<float>&, int, bool);
template void fold_ghosts<double>(SpectrumGrid<double>&, int, bool);
template void fill_ghosts<float>(SpectrumGrid<float>&, int);
template void fill_ghosts<double>(SpectrumGrid<double>&, int);

}  // namespace fvr::detail
