// The Fourier path's gathers: the kernel-weighted sum of the stored half spectrum around one
// index frequency, vectorised for a width compiled in (W) or read from the tap tables (W = 0,
// width_dispatch.h), with its prefetch and footprint check, and scalar for any width. Internal.
#pragma once

#include <cmath>
#include <complex>

#include "fvr/kernel.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"
#include "resample/taps.h"
#include "util/check.h"
#include "util/simd.h"

namespace fvr::detail {

// The w x w rows of a sample's taps where they are contiguous in y and z (from p, rows `row`
// and planes `plane` elements apart), each a vector Acc (2 WP reals of a complex grid, WP of the
// Hartley path's real one), weighted by wy[ty] along y and wz[tz] along z and summed; with Deriv,
// also weighted by the y and z weights' derivatives ey and ez (sum of wz ey + ez wy) into dacc,
// the rows loaded once.
template <typename Acc, bool Deriv, typename E, typename Wy, typename Wz>
[[gnu::always_inline]] inline Acc sum_rows(const E* p, long row, long plane, int w, const Wy& wy,
                                           const Wz& wz, [[maybe_unused]] const Wy& ey,
                                           [[maybe_unused]] const Wz& ez,
                                           [[maybe_unused]] Acc& dacc) {
  Acc acc = {};
  for (int tz = 0; tz < w; ++tz, p += plane) {
    const E* q = p;
    Acc r = load<Acc>(q);
    Acc inner = wy[0] * r, dinner = {};
    if constexpr (Deriv) dinner = ey[0] * r;
    for (int ty = 1; ty < w; ++ty) {
      r = load<Acc>(q += row);
      inner += wy[ty] * r;
      if constexpr (Deriv) dinner += ey[ty] * r;
    }
    acc += wz[tz] * inner;
    if constexpr (Deriv) dacc += wz[tz] * dinner + ez[tz] * inner;
  }
  return acc;
}

// The sum of sum_rows alone (no derivative).
template <typename Acc, typename E, typename Wy, typename Wz>
[[gnu::always_inline]] inline Acc sum_rows(const E* p, long row, long plane, int w, const Wy& wy,
                                           const Wz& wz) {
  Acc unused = {};
  return sum_rows<Acc, false>(p, row, plane, w, wy, wz, wy, wz, unused);
}

// Kernel-weighted sum of the grid around index frequency kappa (kappa_x >= 0): the w x w rows
// (w the width, taps_width) of WP consecutive x samples are accumulated as one vector of 2 WP
// reals, then weighted along x by the interleaved x weights (each tap's weight twice, for re and
// im; at the widths compiled one by one all three axes' weights come from one polynomial,
// packed_tap_weights). Taps whose y or z indices leave [0, M) (every sample with |kappa_y M_y| or
// |kappa_z M_z| below w/2, the origin's among them) take the wrapped branch. On a slab of a
// distributed grid the samples whose first z tap is another slab's are zero (the slabs' sums are
// the image); its own samples' z taps are stored planes in a row. With `Deriv`, also the sum's
// derivative along a direction whose index-frequency components times the grid sizes are
// `delta` (sum_a delta_a d/du_a, depth cueing): the tap weights' derivatives on the same taps,
// the rows loaded once and accumulated twice.
template <int W, typename T, bool Deriv, int WP = padded_width(W)>
[[gnu::always_inline]] inline std::complex<T> gather(const SpectrumGrid<T>& G,
                                                     const TapTables<T>& taps, Vec3 kappa,
                                                     [[maybe_unused]] Vec3 delta,
                                                     [[maybe_unused]] std::complex<T>* deriv) {
  using Acc = simd<T, 2 * WP>;
  using Row = simd<T, WP>;
  const int degree = taps.degree, w = taps_width<W>(taps);
  long mx, my, mz;
  const double ux = kappa.x * G.padded[0], uy = kappa.y * G.padded[1], uz = kappa.z * G.padded[2];
  Acc wxx;
  Row wy, wz;
  if constexpr (W > 0) {
    // One polynomial for the three axes
    long m[3];
    const auto packed = packed_tap_weights<W>(taps, {ux, uy, uz}, m);
    mx = m[0], my = m[1], mz = m[2];
    wxx = interleaved_x_taps<W, 2 * WP>(packed);
    wy = axis_taps<W, WP, 1>(packed);
    wz = axis_taps<W, WP, 2>(packed);
  } else {
    wxx = tap_weights<2 * WP>(taps.x.data(), degree, ux, w, mx);
    wy = tap_weights<WP>(taps.yz.data(), degree, uy, w, my);
    wz = tap_weights<WP>(taps.yz.data(), degree, uz, w, mz);
  }
  [[maybe_unused]] Row ey{}, ez{};
  if constexpr (Deriv) {
    ey = static_cast<T>(delta.y) * tap_weights<WP>(taps.dyz.data(), taps.ddegree, uy, w, my);
    ez = static_cast<T>(delta.z) * tap_weights<WP>(taps.dyz.data(), taps.ddegree, uz, w, mz);
  }
  Acc acc = {}, dacc = {};
  const std::complex<T>* base = G.data.data() + G.ghost + mx;
  const long My = G.padded[1], Mz = G.padded[2], row = G.row, plane = My * row;
  my = my < 0 ? my + My : my;
  mz = (mz < 0 ? mz + Mz : mz) - G.z_first;  // the stored plane
  if (G.slab() && (mz < 0 || mz >= G.owned)) {
    // Another slab's sample (its first z tap is there): zero here, gathered there
    if constexpr (Deriv) *deriv = 0;
    return 0;
  }
  if (my + w <= My && mz + w <= G.z_stored) {
    // Taps contiguous in y and z (all but a sliver of samples): constant strides
    acc = sum_rows<Acc, Deriv>(base + mz * plane + my * row, row, plane, w, wy, wz, ey, ez, dacc);
  } else {
    long iy[WP], iz[WP];
    wrapped(w, my, My, iy);
    wrapped(w, mz, Mz, iz);
    for (int tz = 0; tz < w; ++tz)
      for (int ty = 0; ty < w; ++ty) {
        const Acc r = load<Acc>(base + iz[tz] * plane + iy[ty] * row);
        acc += (wz[tz] * wy[ty]) * r;
        if constexpr (Deriv) dacc += (wz[tz] * ey[ty] + ez[tz] * wy[ty]) * r;
      }
  }
  if constexpr (Deriv) {
    const Acc exx =
        static_cast<T>(delta.x) * tap_weights<2 * WP>(taps.dx.data(), taps.ddegree, ux, w, mx);
    *deriv = sum_pairs(acc * exx + dacc * wxx);
  }
  return sum_pairs(acc * wxx);
}

// The kernel-weighted sum around index frequency kappa (kappa_x >= 0, not on a slab) and its
// three partial derivatives with respect to the grid coordinates u_a = kappa_a M_a (`grad`):
// the w x w rows loaded once and weighted by the tap weights and by their derivatives (a
// view's pose gradient). Any width W (0: the tables').
template <int W, typename T, int WP = padded_width(W)>
[[gnu::always_inline]] inline std::complex<T> gather_gradient(const SpectrumGrid<T>& G,
                                                              const TapTables<T>& taps, Vec3 kappa,
                                                              std::complex<T>* grad) {
  using Acc = simd<T, 2 * WP>;
  using Row = simd<T, WP>;
  const int w = taps_width<W>(taps), degree = taps.degree, ddegree = taps.ddegree;
  long mx, my, mz;
  const double ux = kappa.x * G.padded[0], uy = kappa.y * G.padded[1], uz = kappa.z * G.padded[2];
  const Acc wxx = tap_weights<2 * WP>(taps.x.data(), degree, ux, w, mx);
  const Acc exx = tap_weights<2 * WP>(taps.dx.data(), ddegree, ux, w, mx);
  const Row wy = tap_weights<WP>(taps.yz.data(), degree, uy, w, my);
  const Row ey = tap_weights<WP>(taps.dyz.data(), ddegree, uy, w, my);
  const Row wz = tap_weights<WP>(taps.yz.data(), degree, uz, w, mz);
  const Row ez = tap_weights<WP>(taps.dyz.data(), ddegree, uz, w, mz);
  const long My = G.padded[1], Mz = G.padded[2], row = G.row, plane = My * row;
  long iy[WP], iz[WP];
  wrapped(w, my, My, iy);
  wrapped(w, mz, Mz, iz);
  const std::complex<T>* base = G.data.data() + G.ghost + mx;
  Acc acc = {}, accy = {}, accz = {};
  for (int tz = 0; tz < w; ++tz) {
    Acc inner = {}, dinner = {};
    for (int ty = 0; ty < w; ++ty) {
      const Acc r = load<Acc>(base + iz[tz] * plane + iy[ty] * row);
      inner += wy[ty] * r;
      dinner += ey[ty] * r;
    }
    acc += wz[tz] * inner;
    accy += wz[tz] * dinner;
    accz += ez[tz] * inner;
  }
  grad[0] = sum_pairs(acc * exx);
  grad[1] = sum_pairs(accy * wxx);
  grad[2] = sum_pairs(accz * wxx);
  return sum_pairs(acc * wxx);
}

// A sample's gather worked out ahead of its loads (prepare_run, then gather_prepared): the x
// weights (each twice, for re and im), the three axes' packed weights (packed_tap_weights) and
// the first row's offset in the grid's data.
template <int W, typename T>
struct PreparedGather {
  static constexpr int WP = padded_width(W), N = packed_lanes(W);
  alignas(64) T wxx[2 * WP];
  alignas(64) T packed[N];
  long offset;
};

// The samples kappa_i = base + (k0 + i) step, i < n <= Chunk (Chunk a multiple of 8), of a
// resampler compiled for W > 0, prepared for gather_prepared: each flipped to kappa_x >= 0 where it
// is negative (flip[i]); ready[i] false, with nothing prepared, where gather takes its other
// branches (taps that wrap in y or z, another slab's sample): those are gathered one by one.
template <int W, typename T, int Chunk>
[[gnu::always_inline]] inline void prepare_run(const SpectrumGrid<T>& G, const TapTables<T>& taps,
                                               Vec3 base, Vec3 step, long k0, long n,
                                               PreparedGather<W, T>* out, bool* ready, bool* flip) {
  constexpr int WP = padded_width(W);
  FVR_CHECK(taps.width == W && !taps.packed.empty(),
            "tap tables of width " << taps.width << " for a resampler of width " << W);
  alignas(64) T s[3][Chunk];
  alignas(64) int m[3][Chunk];
  run_taps<W, T, Chunk>(G.padded, base, step, k0, n, s, m, flip);
  const long My = G.padded[1], Mz = G.padded[2];
  for (long i = 0; i < n; ++i) {
    const long my = m[1][i] < 0 ? m[1][i] + My : m[1][i];
    const long mz = (m[2][i] < 0 ? m[2][i] + Mz : m[2][i]) - G.z_first;
    ready[i] = my + W <= My && mz >= 0 && mz + W <= G.z_stored && !(G.slab() && mz >= G.owned);
    if (!ready[i]) continue;
    const auto packed = packed_taps_at<W>(taps, s[0][i], s[1][i], s[2][i]);
    store(out[i].wxx, interleaved_x_taps<W, 2 * WP>(packed));
    store(out[i].packed, packed);
    out[i].offset = G.ghost + m[0][i] + (mz * My + my) * G.row;
  }
}

// The kernel-weighted sum of a prepared sample (sum_rows, as in gather's contiguous branch).
template <int W, typename T>
[[gnu::always_inline]] inline std::complex<T> gather_prepared(const SpectrumGrid<T>& G,
                                                              const PreparedGather<W, T>& s) {
  constexpr int WP = padded_width(W);
  using Acc = simd<T, 2 * WP>;
  const long row = G.row, plane = G.padded[1] * row;
  const Acc acc =
      sum_rows<Acc>(G.data.data() + s.offset, row, plane, W, s.packed + W, s.packed + 2 * W);
  return sum_pairs(acc * load<Acc>(s.wxx));
}

// The kernel-weighted sum alone (see gather).
template <int W, typename T>
[[gnu::always_inline]] inline std::complex<T> interpolate_w(const SpectrumGrid<T>& G,
                                                            const TapTables<T>& taps, Vec3 kappa) {
  return gather<W, T, false>(G, taps, kappa, {}, nullptr);
}

// The sum and its derivative along delta (see gather).
template <int W, typename T>
[[gnu::always_inline]] inline std::complex<T> interpolate_dw(const SpectrumGrid<T>& G,
                                                             const TapTables<T>& taps, Vec3 kappa,
                                                             Vec3 delta, std::complex<T>& deriv) {
  return gather<W, T, true>(G, taps, kappa, delta, &deriv);
}

// Asks for the rows a later sample will gather (the access pattern, w x w short rows jumping
// between planes, is one the hardware prefetchers do not follow).
template <typename T>
[[gnu::always_inline]] inline void prefetch_taps(const SpectrumGrid<T>& G, int w, Vec3 kappa) {
  if (kappa.x < 0) kappa = -kappa;
  const long mx = static_cast<long>(std::ceil(kappa.x * G.padded[0] - 0.5 * w));
  long my = static_cast<long>(std::ceil(kappa.y * G.padded[1] - 0.5 * w));
  long mz = static_cast<long>(std::ceil(kappa.z * G.padded[2] - 0.5 * w));
  const long My = G.padded[1], Mz = G.padded[2];
  my = my < 0 ? my + My : my;
  mz = (mz < 0 ? mz + Mz : mz) - G.z_first;
  if (my + w > My || mz < 0 || mz + w > G.z_stored) return;
  const char* p =
      reinterpret_cast<const char*>(G.data.data() + G.ghost + mx + mz * My * G.row + my * G.row);
  for (int tz = 0; tz < w; ++tz)
    for (int ty = 0; ty < w; ++ty) {
      const char* r =
          p + (tz * My * G.row + ty * G.row) * static_cast<long>(sizeof(std::complex<T>));
      __builtin_prefetch(r);
      __builtin_prefetch(r + 63);
    }
}

// The x footprint of a sample at |kappa_x| (the widest of a run at its ends) within the row:
// the padded_width(W) lanes loaded by a resampler compiled for W running at width w.
template <int W, typename T>
void check_footprint(const SpectrumGrid<T>& G, int w, double kappa_x) {
  const long mx = static_cast<long>(std::ceil(std::abs(kappa_x) * G.padded[0] - 0.5 * w));
  FVR_CHECK(mx >= -G.ghost && mx + padded_width(W) <= G.padded[0] / 2 + 1 + G.ghost + G.tail,
            "kernel footprint " << mx << " .. " << mx + padded_width(W) - 1
                                << " outside the stored columns of M_x = " << G.padded[0]);
}

// Kernel-weighted sum at one index frequency (kappa_x >= 0), any width (for single
// evaluations).
template <typename T>
std::complex<T> interpolate(const SpectrumGrid<T>& G, const Kernel& kernel, Vec3 kappa) {
  const int w = kernel.width();
  double wx[16], wy[16], wz[16];
  const long mx = kernel.taps(kappa.x * G.padded[0], wx);
  const long my = kernel.taps(kappa.y * G.padded[1], wy);
  const long mz = kernel.taps(kappa.z * G.padded[2], wz);
  std::complex<double> sum = 0;
  for (int tz = 0; tz < w; ++tz)
    for (int ty = 0; ty < w; ++ty) {
      const long y = ((my + ty) % G.padded[1] + G.padded[1]) % G.padded[1];
      const long z = ((mz + tz) % G.padded[2] + G.padded[2]) % G.padded[2];
      const std::complex<T>* p = G.at(mx, y, z);
      for (int tx = 0; tx < w; ++tx) sum += wz[tz] * wy[ty] * wx[tx] * std::complex<double>(p[tx]);
    }
  return std::complex<T>(sum);
}

}  // namespace fvr::detail
