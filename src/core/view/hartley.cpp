// The Hartley path (paper section 5.1): the volume's true 3-D discrete Hartley transform, slice
// resampled from it, inverse 2-D Hartley transform. Real in, real out; no complex FFT.
//
// FFTW's multi-dimensional DHT is separable (a product of 1-D cas kernels); the true transform
// with cas(sum of angles) follows from it by reflections (Bracewell):
//   2 cas(x + y + z) = cas(x) cas(y) cas(-z) + cas(x) cas(-y) cas(z) + cas(-x) cas(y) cas(z)
//                      - cas(-x) cas(-y) cas(-z),
//   2 cas(x + y) = cas(x) cas(y) + cas(x) cas(-y) + cas(-x) cas(y) - cas(-x) cas(-y).
// The Fourier transform F = A + iB of real data has H(m) = A - B and H(-m) = A + B, which is how
// the centring shift and the view's phase are applied to Hartley values.
#include <cmath>
#include <numbers>

#include "fvr/memory.h"
#include "fvr/threads.h"
#include "resample/gather.h"
#include "resample/slice_tiles.h"
#include "resample/taps.h"
#include "resample/width_dispatch.h"
#include "util/check.h"
#include "util/fft_plans.h"
#include "util/instantiate.h"
#include "util/simd.h"
#include "view/view_slice.h"

namespace fvr::detail {

namespace {

constexpr double kPi2 = 2 * std::numbers::pi;

// Index m of a reflection in a period M.
inline long reflect(long m, long M) {
  return m == 0 ? 0 : M - m;
}

// The first w lanes of v in reverse order (the lanes past w, zero weights, kept).
template <typename V>
[[gnu::always_inline]] inline V reversed(V v, int w) {
  using T = std::remove_reference_t<decltype(v[0])>;
  constexpr int N = sizeof(V) / sizeof(T);
  using I = simd<std::conditional_t<sizeof(T) == 4, int, long long>, N>;
  I lanes;
  for (int t = 0; t < N; ++t) lanes[t] = t < w ? w - 1 - t : t;
  return __builtin_shuffle(v, lanes);
}

// Kernel-weighted sum of the real grid over the w^3 taps from (mx, my, mz) (wrapped in y and
// z; the periodic tail covers the x taps past M_x).
// The y and z weights are anything indexed by the tap (vectors, pointers, Reversed).
template <int W, typename T, typename Wy, typename Wz, int WP = padded_width(W)>
[[gnu::always_inline]] inline T gather_at(const HartleyGrid<T>& G, int w, long mx, long my, long mz,
                                          simd<T, WP> wx, Wy wy, Wz wz) {
  using Acc = simd<T, WP>;
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2], plane = My * G.row;
  mx = mx < 0 ? mx + Mx : mx;
  my = my < 0 ? my + My : my;
  mz = mz < 0 ? mz + Mz : mz;
  Acc acc = {};
  const T* base = G.data.data() + mx;
  if (my + w <= My && mz + w <= Mz) {
    // Taps contiguous in y and z: constant strides
    acc = sum_rows<Acc>(base + mz * plane + my * G.row, G.row, plane, w, wy, wz);
  } else {
    long iy[WP], iz[WP];
    wrapped(w, my, My, iy);
    wrapped(w, mz, Mz, iz);
    for (int tz = 0; tz < w; ++tz) {
      Acc inner = {};
      for (int ty = 0; ty < w; ++ty)
        inner += wy[ty] * load<Acc>(base + iz[tz] * plane + iy[ty] * G.row);
      acc += wz[tz] * inner;
    }
  }
  acc *= wx;
  T sum = 0;
  for (int i = 0; i < WP; ++i) sum += acc[i];
  return sum;
}

// Weights read backwards from `last` (the reflected taps' weights, the kernels being even).
template <typename T>
struct Reversed {
  const T* last;
  T operator[](int t) const { return last[-t]; }
};

// A sample's pair of gathers worked out ahead of their loads (prepare_pairs, then
// gather_prepared_pair): the x weights and their reversal (zero past the width), the three axes'
// packed weights (packed_taps_at), the first taps, and whether kappa was flipped to kappa_x >= 0.
template <int W, typename T>
struct PreparedPair {
  static constexpr int WP = padded_width(W), N = packed_lanes(W);
  alignas(32) T wx[WP];
  alignas(32) T rwx[WP];
  alignas(64) T packed[N];
  long m[3];
  bool flipped;
};

// The samples base + (k0 + i) step, i < n <= Chunk (Chunk a multiple of 8), of a resampler
// compiled for W > 0, prepared (coordinates eight at a time, then each sample's weights).
template <int W, typename T, int Chunk>
[[gnu::always_inline]] inline void prepare_pairs(const HartleyGrid<T>& G, const TapTables<T>& taps,
                                                 Vec3 base, Vec3 step, long k0, long n,
                                                 PreparedPair<W, T>* out) {
  constexpr int WP = padded_width(W);
  FVR_CHECK(taps.width == W && !taps.packed.empty(),
            "tap tables of width " << taps.width << " for a resampler of width " << W);
  alignas(64) T s[3][Chunk];
  alignas(64) int m[3][Chunk];
  bool flip[Chunk];
  run_taps<W, T, Chunk>(G.padded, base, step, k0, n, s, m, flip);
  for (long i = 0; i < n; ++i) {
    const auto packed = packed_taps_at<W>(taps, s[0][i], s[1][i], s[2][i]);
    store(out[i].wx, axis_taps<W, WP, 0>(packed));
    store(out[i].rwx, reversed_axis_taps<W, WP, 0>(packed));
    store(out[i].packed, packed);
    for (int a = 0; a < 3; ++a) out[i].m[a] = m[a][i];
    out[i].flipped = flip[i];
  }
}

// The pair of gathers of a prepared sample (see gather_pair).
template <int W, typename T>
[[gnu::always_inline]] inline void gather_prepared_pair(const HartleyGrid<T>& G,
                                                        const PreparedPair<W, T>& p, T& plus,
                                                        T& minus) {
  using Row = simd<T, padded_width(W)>;
  const long mx = p.m[0], my = p.m[1], mz = p.m[2];
  const T at = gather_at<W>(G, W, mx, my, mz, load<Row>(p.wx), p.packed + W, p.packed + 2 * W);
  const T reflected =
      gather_at<W>(G, W, -mx - (W - 1), -my - (W - 1), -mz - (W - 1), load<Row>(p.rwx),
                   Reversed<T>{p.packed + 2 * W - 1}, Reversed<T>{p.packed + 3 * W - 1});
  plus = p.flipped ? reflected : at;
  minus = p.flipped ? at : reflected;
}

// Kernel-weighted sums of the real Hartley grid around index frequencies kappa and -kappa (any
// sign): the taps of -kappa are those of kappa reflected, m -> -m, with the same weights in
// reverse order (the kernels are even), so the tap polynomials are evaluated once. The taps are
// those of the one of the two with kappa_x >= 0, as on the Fourier path, which gathers there
// (they differ only where a sample's taps tie, u - w/2 an integer).
template <int W, typename T, int WP = padded_width(W)>
[[gnu::always_inline]] inline void gather_pair(const HartleyGrid<T>& G, const TapTables<T>& taps,
                                               Vec3 kappa, T& plus, T& minus) {
  const bool flipped = kappa.x < 0;
  if (flipped) kappa = -kappa;
  const int w = taps_width<W>(taps);
  long mx, my, mz;
  // (after its wrap, the reflected first x tap is at most M_x - 1, and WP lanes from there stay
  // within the periodic tail)
  static_assert(padded_width(0) - 1 <= HartleyGrid<T>::kTail);
  const auto wx = tap_weights<WP>(taps.yz.data(), taps.degree, kappa.x * G.padded[0], w, mx);
  const auto wy = tap_weights<WP>(taps.yz.data(), taps.degree, kappa.y * G.padded[1], w, my);
  const auto wz = tap_weights<WP>(taps.yz.data(), taps.degree, kappa.z * G.padded[2], w, mz);
  const T at = gather_at<W>(G, w, mx, my, mz, wx, wy, wz);
  const T reflected = gather_at<W>(G, w, -mx - (w - 1), -my - (w - 1), -mz - (w - 1),
                                   reversed(wx, w), reversed(wy, w), reversed(wz, w));
  plus = flipped ? reflected : at;
  minus = flipped ? at : reflected;
}

// Asks for the rows a later gather at kappa (any sign) will read (see gather.h's
// prefetch_taps): the w x w short rows of the real grid.
template <typename T>
[[gnu::always_inline]] inline void prefetch_hartley(const HartleyGrid<T>& G, int w, Vec3 kappa) {
  long m[3];
  for (int a = 0; a < 3; ++a) {
    m[a] = static_cast<long>(std::ceil(kappa[a] * G.padded[a] - 0.5 * w));
    m[a] = m[a] < 0 ? m[a] + G.padded[a] : m[a];
  }
  const long My = G.padded[1], Mz = G.padded[2], plane = My * G.row;
  if (m[1] + w > My || m[2] + w > Mz) return;
  const char* p = reinterpret_cast<const char*>(G.at(m[0], m[1], m[2]));
  for (int tz = 0; tz < w; ++tz)
    for (int ty = 0; ty < w; ++ty) {
      const char* r = p + (tz * plane + ty * G.row) * static_cast<long>(sizeof(T));
      __builtin_prefetch(r);
      __builtin_prefetch(r + padded_width(w) * sizeof(T) - 1);
    }
}

// Adds the samples of line k2 of the slice plane whose bins (k1 mod L1) are in [bin_a,
// bin_b), as Hartley values P(k) = Re X(k) - Im X(k), times `weight`, to row `out` of the
// transform. The lines k1 = -L1/2 and +L1/2 share one bin, each weighted one half (the
// trapezoid rule on the edge of the integration square). With `mirror`, each sample's
// reflection -k, whose transform is conj X(k) (the volume is real; the same two gathers at
// kappa and -kappa give both), is added to row `mirror` as Re X + Im X: line -k2 at half the
// gathers. `half_line`: k1 >= 0 only, the reflections k1 > 0 (the line k2 = 0, its own mirror).
// (Inlined, its lambdas too, into hartley_tile, so that it is compiled for the instruction
// sets of that function's clones.)
template <int W, typename T>
[[gnu::always_inline]] inline void add_hartley_line(const HartleyGrid<T>& G,
                                                    const TapTables<T>& taps, const SliceGrid& s,
                                                    long j, long k2, std::complex<double> row_phase,
                                                    double weight, long bin_a, long bin_b, T* out,
                                                    T* mirror, bool half_line) {
  if (std::abs(k2) > s.k2_limit) return;
  const Vec3 base = static_cast<double>(k2) * s.step2;
  const long n1 = s.L1 / 2;
  const bool any_face = s.halve_face[0] || s.halve_face[1] || s.halve_face[2];
  // (the factors 1/2 of F's parts below folded into the line's)
  const std::complex<T> line_factor(row_phase * (0.5 * s.scale * weight));
  // A sample's transform from its pair of gathers, then its factor (the centring phases, the
  // scale and weight, the Nyquist column's half, the face and filter weights where a view has
  // them) and its two bins: the gathers of a chunk of a run first, the factors after them (the
  // gathers' loop ends at the sums, as in the Fourier path, slice.cpp)
  const auto transform = [&](long k1) __attribute__((always_inline)) {
    const Vec3 kappa = base + static_cast<double>(k1) * s.step1;
    T hp, hm;
    gather_pair<W>(G, taps, kappa, hp, hm);
    return std::complex<T>(hp + hm, hm - hp);
  };
  const auto finish = [&](long k1, std::complex<T> F) __attribute__((always_inline)) {
    const long a = std::abs(k1);
    const std::complex<T> phase(s.phase1[a]);
    std::complex<T> f = multiply(line_factor, k1 >= 0 ? phase : std::conj(phase));
    if (a == n1) f *= T(0.5);
    if (any_face) f *= static_cast<T>(face_weight(s, base + static_cast<double>(k1) * s.step1));
    if (s.weighted)
      f *= static_cast<T>(s.taper1[a] * s.taper2[j] *
                          s.filter.response(std::hypot(k1 * s.d1, k2 * s.d2)));
    const std::complex<T> X = multiply(F, f);
    out[k1 >= 0 ? k1 : k1 + s.L1] += X.real() - X.imag();
    if (mirror && !(half_line && k1 == 0)) mirror[k1 > 0 ? s.L1 - k1 : -k1] += X.real() + X.imag();
  };
  // Non-negative and negative k1 inside the Nyquist box and the bins (bin b > n1 is k1 = b -
  // L1, bin n1 both n1 and -n1), each run's ends checked (one loop for both signs, so that the
  // sample code is compiled once)
  const auto [p0, p1] = inside_box(base, s.step1, n1);
  const auto [m0, m1] = inside_box(base, -s.step1, n1);
  const long first[2] = {std::max({p0, 0L, bin_a}), std::max({m0, 1L, s.L1 - bin_b + 1})};
  const long last[2] = {std::min({p1, s.k1_limit, bin_b - 1}),
                        std::min({m1, s.k1_limit, s.L1 - std::max(bin_a, n1)})};
  const int runs = half_line ? 1 : 2;
#pragma GCC unroll 1
  for (int r = 0; r < runs; ++r) {
    if (first[r] > last[r]) continue;
    const long sign = r == 0 ? 1 : -1;
    const Vec3 step = static_cast<double>(sign) * s.step1;
    check_run_in_box(base + static_cast<double>(first[r]) * step,
                     base + static_cast<double>(last[r]) * step);
    constexpr long kChunk = 32;
    std::complex<T> sums[kChunk];
    for (long c0 = first[r]; c0 <= last[r]; c0 += kChunk) {
      const long c1 = std::min(last[r] + 1, c0 + kChunk);
      if constexpr (W > 0) {
        // The chunk's weights first, then the loads and multiply-adds alone (as slice.cpp)
        PreparedPair<W, T> prepared[kChunk];
        prepare_pairs<W, T, kChunk>(G, taps, base, step, c0, c1 - c0, prepared);
        for (long k = c0; k < c1; ++k) {
          T hp, hm;
          gather_prepared_pair<W>(G, prepared[k - c0], hp, hm);
          sums[k - c0] = std::complex<T>(hp + hm, hm - hp);
        }
      } else {
        for (long k = c0; k < c1; ++k) sums[k - c0] = transform(sign * k);
      }
      for (long k = c0; k < c1; ++k) finish(sign * k, sums[k - c0]);
    }
  }
}

// The bins [bin_a, bin_b) of rows j and L2 - j (0 <= j <= L2/2) of the full slice plane
// `plane` (zeroed): line k2 = j and its reflection -j from the same gathers. The image's
// Nyquist row stands for the lines k2 = -L2/2 and +L2/2, each weighted one half (the second
// the reflection of the first); its reflections land in other bins of the same row, so it is
// resampled whole, by the tile of its first bins.
template <int W, typename T>
FVR_TARGET_CLONES void hartley_tile(const HartleyGrid<T>& G, const TapTables<T>& taps,
                                    const SliceGrid& s, long j, long bin_a, long bin_b, T* plane) {
  const long n2 = s.L2 / 2, L1 = s.L1;
  T* out = plane + j * L1;
  // Line 0 is its own mirror (its half k1 >= 0 gives both), the Nyquist line stands for -n2 and
  // n2 (half weight each, the second the mirror of the first); every other line fills row L2 - j
  // as its mirror. One call, so that the line's code is inlined once.
  T* mirror = out;
  const bool nyquist = j == n2 && j != 0;
  if (nyquist) {
    if (bin_a != 0) return;
    bin_b = L1;
  }
  if (j != 0 && j != n2) mirror = plane + (s.L2 - j) * L1;
  add_hartley_line<W>(G, taps, s, j, j, nyquist ? std::conj(s.phase2[j]) : s.phase2[j],
                      nyquist ? 0.5 : 1, bin_a, bin_b, out, mirror, j == 0);
}

template <typename T>
using HartleyTileFn = void (*)(const HartleyGrid<T>&, const TapTables<T>&, const SliceGrid&, long,
                               long, long, T*);

// Fourier values at nodes [j0, j1) of index frequency kappa (any sign), from the Hartley
// values at kappa and -kappa: F = A + iB with H(k) = A - B and H(-k) = A + B.
template <int W, typename T>
FVR_TARGET_CLONES void hartley_nodes_w(const HartleyGrid<T>& G, const TapTables<T>& taps,
                                       const Vec3* kappa, std::size_t j0, std::size_t j1,
                                       std::complex<T>* out) {
  constexpr std::size_t kAhead = 8;
  const int w = taps_width<W>(taps);
  for (std::size_t j = j0; j < j1; ++j) {
    if (j + kAhead < j1) {
      prefetch_hartley(G, w, kappa[j + kAhead]);
      prefetch_hartley(G, w, -kappa[j + kAhead]);
    }
    T plus, minus;
    gather_pair<W>(G, taps, kappa[j], plus, minus);
    out[j] = std::complex<T>(T(0.5) * (plus + minus), T(0.5) * (minus - plus));
  }
}

// The row resampler compiled for the kernel's width (dispatched once per view).
template <typename T>
HartleyTileFn<T> hartley_tile_function(int width) {
  return dispatch_resampler_width(
      width, [](auto w) -> HartleyTileFn<T> { return &hartley_tile<decltype(w)::value, T>; });
}

}  // namespace

namespace {

// The separable 3-D DHT in G made the true cas transform, shifted to centre on voxel c, one
// group of the eight reflections (+-m_x, +-m_y, +-m_z) at a time.
template <typename T>
void separable_to_centred_cas(HartleyGrid<T>& G, int threads) {
  const std::array<long, 3>& padded = G.padded;
  const long Mx = padded[0], My = padded[1], Mz = padded[2];
  std::array<std::vector<std::complex<double>>, 3> ramp;
  for (int ax = 0; ax < 3; ++ax) {
    ramp[ax].resize(padded[ax]);
    for (long m = 0; m < padded[ax]; ++m)
      ramp[ax][m] =
          std::polar(1.0, kPi2 * static_cast<double>((m * G.centre[ax]) % padded[ax]) / padded[ax]);
  }
  parallel_for(Mz / 2 + 1, threads, [&](std::int64_t c0, std::int64_t c1) {
    for (long c = c0; c < c1; ++c)
      for (long b = 0; b <= My / 2; ++b)
        for (long a = 0; a <= Mx / 2; ++a) {
          const long xs[2] = {a, reflect(a, Mx)}, ys[2] = {b, reflect(b, My)},
                     zs[2] = {c, reflect(c, Mz)};
          double sep[8], H[8];  // the separable transform's values, the true transform's
          for (int q = 0; q < 8; ++q) sep[q] = *G.at(xs[q & 1], ys[(q >> 1) & 1], zs[q >> 2]);
          for (int q = 0; q < 8; ++q)  // q bits: reflected x, y, z
            H[q] = 0.5 * (sep[q ^ 4] + sep[q ^ 2] + sep[q ^ 1] - sep[q ^ 7]);
          for (int q = 0; q < 8; ++q) {
            const long x = xs[q & 1], y = ys[(q >> 1) & 1], z = zs[q >> 2];
            const double A = 0.5 * (H[q] + H[q ^ 7]), B = 0.5 * (H[q ^ 7] - H[q]);
            const std::complex<double> Fc =
                std::complex<double>(A, B) * (ramp[0][x] * ramp[1][y] * ramp[2][z]);
            *G.at(x, y, z) = static_cast<T>(Fc.real() - Fc.imag());
          }
        }
  });
}

}  // namespace

template <typename T, typename S>
std::unique_ptr<HartleyGrid<T>> build_hartley(const TransformPlan& plan, const S* data) {
  const VolumeGeometry& vol = plan.geometry;
  const int threads = plan.threads;
  const std::array<long, 3> padded = padded_size_for(vol.size, plan.settings);
  auto grid = std::make_unique<HartleyGrid<T>>();
  auto& G = *grid;
  for (int a = 0; a < 3; ++a) {
    G.n[a] = static_cast<long>(vol.size[a]);
    G.centre[a] = G.n[a] / 2;
  }
  G.padded = padded;
  G.row = padded[0] + G.tail;
  const long Mx = padded[0], My = padded[1], Mz = padded[2];
  G.data = HugeArray<T>(static_cast<std::size_t>(Mz * My * G.row));

  // Zero-pad and premultiply
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z) std::fill(G.at(0, 0, z), G.at(0, 0, z) + My * G.row, T(0));
  });
  premultiply<T, S>(
      vol, data, plan.kernel, padded, G.centre, threads,
      [&](long y, long z) { return G.at(0, y, z); }, plan.premultiply);

  // Separable 3-D DHT, in place
  {
    const int n[3] = {static_cast<int>(Mz), static_cast<int>(My), static_cast<int>(Mx)};
    const int embed[3] = {n[0], n[1], static_cast<int>(G.row)};
    const Plan<T> dht("the 3-D Hartley transform",
                      [&] { return Fftw<T>::dht(3, n, embed, G.at(0, 0, 0)); });
    dht.execute(threads);
  }

  separable_to_centred_cas(G, threads);

  // Periodic tail
  parallel_for(Mz, threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y)
        for (long t = 0; t < G.tail; ++t) *G.at(Mx + t, y, z) = *G.at(t % Mx, y, z);
  });

  return grid;
}

template <typename T>
Image project_view(const TransformPlan& plan, const HartleyGrid<T>& G, const View& view,
                   const ProjectOptions& options, ProjectStats* stats) {
  const Kernel& kernel = plan.kernel;
  const int threads = plan.threads;
  check_request(view, options);
  if (options.energy_threshold > 0)
    throw UsageError("energy thresholding is available on the Fourier path only");
  if (options.lighting.active())
    throw UsageError("depth cueing and shading are available on the Fourier path only");
  const SliceGrid s =
      view_slice(plan.geometry, G.centre, view, options, plan.settings.period, plan.memory_limit,
                 [](const std::array<int, 2>& L) { return 2.0 * L[0] * L[1] * sizeof(T); });
  const TapTables<T> taps(kernel);

  // Resample the full slice plane as Hartley values (into a kept buffer: fresh pages cost
  // their first touch, 10 % of a 512^2 view)
  const auto work = G.workspaces.take();
  work->reserve(static_cast<std::size_t>(s.L2) * (s.L1 / 2 + 1),
                static_cast<std::size_t>(s.L2) * s.L1);
  T* slice = work->plane.data();
  const auto tile_fn = hartley_tile_function<T>(kernel.width());
  parallel_for(s.L2, threads, [&](std::int64_t j0, std::int64_t j1) {
    std::fill(slice + j0 * s.L1, slice + j1 * s.L1, T(0));
  });
  // Rows 0 .. L2/2 and all bins in tiles, like the Fourier path's (slice_tiles.h): compact
  // patches of the grid around kappa and -kappa, both asked for a tile ahead
  const int w = kernel.width();
  for_each_tile_row(
      s.L2 / 2 + 1, s.L1, threads,
      [&](long j, long b) {
        const Vec3 base = static_cast<double>(j) * s.step2;
        const Vec3 kappa = base + static_cast<double>(b <= s.L1 / 2 ? b : b - s.L1) * s.step1;
        if (std::abs(kappa.x) <= 0.5 && std::abs(kappa.y) <= 0.5 && std::abs(kappa.z) <= 0.5) {
          prefetch_hartley(G, w, kappa);
          prefetch_hartley(G, w, -kappa);
        }
      },
      [&](long j, long b0, long b1) { tile_fn(G, taps, s, j, b0, b1, slice); });

  // True 2-D cas transform: Re - Im of the plane's discrete Fourier transform, whose columns
  // beyond L1/2 are the conjugates of those at -k (Hermitian: the plane is real)
  const std::complex<T>* spectrum = work->slice.data();
  // (FFTW's own 2-D DHT is the separable one, and slower than this transform whether estimated
  // or measured: bench/results/design-choices.txt)
  fft_plan<T>(FftKind::r2c_2d, s.L2, s.L1)->execute_r2c(slice, work->slice.data(), threads);
  Image img(view.width, view.height, view.pixel_spacing);
  const long half = s.L1 / 2 + 1;
  parallel_for(view.height, threads, [&](std::int64_t b0, std::int64_t b1) {
    for (long b = b0; b < b1; ++b)
      for (long a = 0; a < view.width; ++a) {
        const bool mirrored = a >= half;
        const std::complex<T> X =
            mirrored ? std::conj(spectrum[static_cast<std::size_t>(reflect(b, s.L2)) * half +
                                          reflect(a, s.L1)])
                     : spectrum[static_cast<std::size_t>(b) * half + a];
        img.at(static_cast<int>(a), static_cast<int>(b)) = static_cast<float>(X.real() - X.imag());
      }
  });
  if (stats) {
    *stats = ProjectStats{};
    stats->period = std::min(s.L1, s.L2) * view.pixel_spacing;
  }
  return img;
}

template <typename T>
void hartley_nodes(const HartleyGrid<T>& G, const Kernel& kernel, const Vec3* kappa, std::size_t n,
                   int threads, std::complex<T>* out) {
  using Fn = void (*)(const HartleyGrid<T>&, const TapTables<T>&, const Vec3*, std::size_t,
                      std::size_t, std::complex<T>*);
  const TapTables<T> taps(kernel);
  const Fn fn = dispatch_resampler_width(
      kernel.width(), [](auto w) -> Fn { return &hartley_nodes_w<decltype(w)::value, T>; });
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    fn(G, taps, kappa, static_cast<std::size_t>(j0), static_cast<std::size_t>(j1), out);
  });
}

template <typename T>
std::complex<double> transform_at(const TransformPlan& plan, const HartleyGrid<T>& G, Vec3 eta) {
  const VolumeGeometry& geom = plan.geometry;
  const Kernel& kernel = plan.kernel;
  const Vec3 kappa = index_frequency(geom, eta);
  for (int a = 0; a < 3; ++a)
    if (std::abs(kappa[a]) > 0.5 + 1e-6) return 0;
  // Hartley values at +kappa and -kappa, any kernel width
  const auto at = [&](Vec3 k) {
    double w[3][16];
    long m[3];
    for (int a = 0; a < 3; ++a) m[a] = kernel.taps(k[a] * G.padded[a], w[a]);
    double sum = 0;
    for (int tz = 0; tz < kernel.width(); ++tz)
      for (int ty = 0; ty < kernel.width(); ++ty)
        for (int tx = 0; tx < kernel.width(); ++tx) {
          const long x = ((m[0] + tx) % G.padded[0] + G.padded[0]) % G.padded[0];
          const long y = ((m[1] + ty) % G.padded[1] + G.padded[1]) % G.padded[1];
          const long z = ((m[2] + tz) % G.padded[2] + G.padded[2]) % G.padded[2];
          sum += w[2][tz] * w[1][ty] * w[0][tx] * *G.at(x, y, z);
        }
    return sum;
  };
  const double hp = at(kappa), hm = at(-kappa);
  return voxel_volume(geom) * std::polar(1.0, -kPi2 * dot(eta, centre_world(geom, G.centre))) *
         std::complex<double>(0.5 * (hp + hm), 0.5 * (hm - hp));
}

#define FVR_HARTLEY(T)                                                                             \
  template void hartley_nodes(const HartleyGrid<T>&, const Kernel&, const Vec3*, std::size_t, int, \
                              std::complex<T>*);                                                   \
  template std::complex<double> transform_at(const TransformPlan&, const HartleyGrid<T>&, Vec3);   \
  template Image project_view(const TransformPlan&, const HartleyGrid<T>&, const View&,            \
                              const ProjectOptions&, ProjectStats*);
FVR_FOR_EACH_PRECISION(FVR_HARTLEY)
#undef FVR_HARTLEY
#define FVR_HARTLEY_BUILD(T, S) \
  template std::unique_ptr<HartleyGrid<T>> build_hartley<T, S>(const TransformPlan&, const S*);
FVR_FOR_EACH_PRECISION_AND_DATA(FVR_HARTLEY_BUILD)
#undef FVR_HARTLEY_BUILD

}  // namespace fvr::detail
