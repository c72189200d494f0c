#include "view/quadrature/image_transform.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "fvr/error.h"
#include "fvr/fftw.h"
#include "fvr/settings.h"
#include "fvr/threads.h"
#include "util/instantiate.h"
#include "view/quadrature/gauss_legendre.h"

namespace fvr::detail {

namespace {

constexpr int kLanes = 16;  // the widest kernel's taps

// Spreading width for a tolerance on a twice-fine grid: one more than its digits and a half
// (FINUFFT's rule, error about 10^(1 - w) at beta = 2.30 w, is up to 2.5 times above eps
// without the half), two more beyond 7 digits, where that beta falls short of it by up to
// three times (measured, quadrature_test.cpp).
int spread_width_for(double eps) {
  const int digits = static_cast<int>(std::ceil(-std::log10(std::clamp(eps, 1e-15, 0.1)) + 0.5));
  return std::clamp(digits + (digits > 7 ? 2 : 1), 2, 16);
}

long fine_size_for(int n, int w) {
  return fft_size(std::max<long>(2L * n, 2L * w));
}

}  // namespace

template <typename T>
double ImageTransform<T>::kernel(double z) const {
  const double t = 2 * z / w_;
  return std::abs(t) < 1 ? std::exp(beta_ * (std::sqrt(1 - t * t) - 1)) : 0;
}

template <typename T>
double ImageTransform<T>::bytes(int width, int height, double eps, int threads) {
  const int w = spread_width_for(eps);
  const double n1 = fine_size_for(width, w), n2 = fine_size_for(height, w);
  return (threads + 1.0) * n2 * (n1 / 2 + 1) * sizeof(std::complex<T>) + n1 * n2 * sizeof(T);
}

template <typename T>
ImageTransform<T>::ImageTransform(int width, int height, double eps)
    : width_(width), height_(height), w_(spread_width_for(eps)), beta_(2.30 * w_) {
  n1_ = fine_size_for(width, w_);
  n2_ = fine_size_for(height, w_);
  // The kernel's transform by Gauss-Legendre over its support (it is smooth there)
  const GaussLegendre& g = gauss_legendre(4 * w_ + 40);
  const auto transform = [&](double nu) {
    double s = 0;
    for (std::size_t i = 0; i < g.nodes.size(); ++i) {
      const double z = 0.5 * w_ * g.nodes[i];
      s += g.weights[i] * kernel(z) * std::cos(2 * std::numbers::pi * nu * z);
    }
    return 0.5 * w_ * s;
  };
  deconv1_.resize(width);
  for (int a = 0; a < width; ++a) deconv1_[a] = 1 / transform(double(a - width / 2) / n1_);
  deconv2_.resize(height);
  for (int b = 0; b < height; ++b) deconv2_[b] = 1 / transform(double(b - height / 2) / n2_);
  // Tap i at offset sigma in [0, 1) weighs phi(i - w/2 + sigma): a polynomial of degree w + 1
  // in y = 2 sigma - 1 (within a twentieth of 10^(1 - w) of the kernel), interpolated at the
  // Chebyshev points and kept in powers of y for Horner's scheme, as FINUFFT evaluates its kernel
  const int m = w_ + 2;
  coef_.assign(static_cast<std::size_t>(m) * kLanes, 0);
  for (int i = 0; i < w_; ++i) {
    std::vector<double> cheb(m, 0), tk(m, 0), tk1(m, 0), tk2(m, 0);
    for (int j = 0; j < m; ++j) {
      const double y = std::cos(std::numbers::pi * (j + 0.5) / m);
      const double f = kernel(i - 0.5 * w_ + 0.5 * (y + 1));
      for (int k = 0; k < m; ++k)
        cheb[k] += (k == 0 ? 1.0 : 2.0) / m * f * std::cos(std::numbers::pi * k * (j + 0.5) / m);
    }
    // sum_k cheb_k T_k(y) in powers of y (T_k by its recurrence)
    tk2[0] = 1;             // T_0
    if (m > 1) tk1[1] = 1;  // T_1
    for (int p = 0; p < m; ++p) coef_[p * kLanes + i] += cheb[0] * tk2[p];
    if (m > 1)
      for (int p = 0; p < m; ++p) coef_[p * kLanes + i] += cheb[1] * tk1[p];
    for (int k = 2; k < m; ++k) {
      for (int p = 0; p < m; ++p) tk[p] = (p > 0 ? 2 * tk1[p - 1] : 0) - tk2[p];
      for (int p = 0; p < m; ++p) coef_[p * kLanes + i] += cheb[k] * tk[p];
      tk2 = tk1;
      tk1 = tk;
    }
  }
  c2r_ = fft_plan<T>(FftKind::c2r_2d, int(n2_), int(n1_));
  r2c_ = fft_plan<T>(FftKind::r2c_2d, int(n2_), int(n1_));
}

template <typename T>
std::unique_ptr<typename ImageTransform<T>::Buffers> ImageTransform<T>::take(int slots) const {
  std::unique_ptr<Buffers> b;
  {
    std::lock_guard lock(pool_mutex_);
    if (!pool_.empty()) {
      b = std::move(pool_.back());
      pool_.pop_back();
    }
  }
  if (!b) {
    b = std::make_unique<Buffers>();
    b->real = FftwArray<T>(static_cast<std::size_t>(n2_) * n1_);
  }
  while (static_cast<int>(b->grids.size()) < slots)
    b->grids.emplace_back(static_cast<std::size_t>(n2_) * (n1_ / 2 + 1));
  return b;
}

template <typename T>
void ImageTransform<T>::give(std::unique_ptr<Buffers> b) const {
  std::lock_guard lock(pool_mutex_);
  if (pool_.size() < 2) pool_.push_back(std::move(b));
}

namespace {

inline long wrap(long l, long n) {
  l %= n;
  return l < 0 ? l + n : l;
}

// The kernel's W weights at grid position u (Horner's scheme on all lanes at once): the first
// tap l0 = ceil(u - W/2), then phi(l0 + i - u).
template <int W>
[[gnu::always_inline]] inline long kernel_weights(const double* coef, double u, double* phi) {
  const long l0 = static_cast<long>(std::ceil(u - 0.5 * W));
  const double y = 2 * (static_cast<double>(l0) - u + 0.5 * W) - 1;
  double acc[W];
  for (int i = 0; i < W; ++i) acc[i] = coef[(W + 1) * kLanes + i];
  for (int k = W; k >= 0; --k)
    for (int i = 0; i < W; ++i) acc[i] = acc[i] * y + coef[k * kLanes + i];
  for (int i = 0; i < W; ++i) phi[i] = acc[i];
  return l0;
}

// The run of nodes [j, end) that share node j's row (its t2: the rule makes a row's nodes in
// turn, t1 ascending): the row's weights across (first tap b0) and the span [lo, hi] of its
// nodes' taps along it.
template <int W>
struct RowSpan {
  std::size_t end;
  long b0, lo, hi;
  double p2[W];
};
template <int W>
RowSpan<W> row_span(const double* coef, long n1, long n2, const double* t1, const double* t2,
                    std::size_t j, std::size_t j1) {
  RowSpan<W> r;
  r.end = j + 1;
  while (r.end < j1 && t2[r.end] == t2[j]) ++r.end;
  r.b0 = kernel_weights<W>(coef, t2[j] * n2, r.p2);
  r.lo = static_cast<long>(std::ceil(t1[j] * n1 - 0.5 * W));
  r.hi = static_cast<long>(std::ceil(t1[r.end - 1] * n1 - 0.5 * W)) + W - 1;
  return r;
}

// Nodes [j0, j1) spread onto the stored half (n2 rows of n1/2 + 1) of the periodic grid: each
// node at t (value c) and its mirror at -t (value conj c) on the node's taps negated, so that
// the grid is exactly Hermitian; each kept where it falls in the stored half. A row's nodes
// share their t2: they are spread along it into a line first (w taps each), and the line into
// the grid's w rows (w^2 taps a grid cell, not a node: a row holds more nodes than cells).
template <int W, typename T>
void spread_nodes(const double* coef, long n1, long n2, const double* t1, const double* t2,
                  const std::complex<T>* c, std::size_t j0, std::size_t j1, std::complex<T>* G) {
  const long half = n1 / 2 + 1;
  std::vector<std::complex<T>> line;
  double p1[W];
  for (std::size_t j = j0; j < j1;) {
    const auto [e, b0, lo, hi, p2] = row_span<W>(coef, n1, n2, t1, t2, j, j1);
    // The row's nodes along the line [lo, hi]
    line.assign(static_cast<std::size_t>(hi - lo + 1), std::complex<T>(0));
    for (std::size_t k = j; k < e; ++k) {
      const long a0 = kernel_weights<W>(coef, t1[k] * n1, p1);
      std::complex<T>* l = line.data() + (a0 - lo);
      for (int i = 0; i < W; ++i) l[i] += c[k] * static_cast<T>(p1[i]);
    }
    // The line into the grid's rows, and its mirror into the mirrored rows where it falls in
    // the stored half
    for (int i2 = 0; i2 < W; ++i2) {
      const T w2 = static_cast<T>(p2[i2]);
      std::complex<T>* row = G + wrap(b0 + i2, n2) * half;
      std::complex<T>* mirror = G + wrap(-(b0 + i2), n2) * half;
      // The cells 1 .. half - 2 take the line alone (their mirrors lie beyond the half)
      const long f0 = std::max(lo, 1L), f1 = std::min(hi, half - 2);
      for (long x = lo; x <= hi; ++x) {
        if (x == f0 && f0 <= f1) {
          const std::complex<T>* l = line.data() + (f0 - lo);
          std::complex<T>* g = row + f0;
          for (long k = 0; k <= f1 - f0; ++k) g[k] += w2 * l[k];
          x = f1;
          continue;
        }
        const std::complex<T> v = w2 * line[x - lo];
        const long d = wrap(x, n1), m = wrap(-x, n1);
        if (d < half) row[d] += v;
        if (m < half) mirror[m] += std::conj(v);
      }
    }
    j = e;
  }
}

// The transpose: each node's kernel-weighted sum of Y over its taps, Y(l) for l1 beyond the
// stored half read as conj Y(-l) (the image is real), times 2; a row's nodes from one line,
// the w grid rows weighed into it first.
template <int W, typename T>
void interpolate_nodes(const double* coef, long n1, long n2, const double* t1, const double* t2,
                       const std::complex<T>* Y, std::size_t j0, std::size_t j1,
                       std::complex<T>* out) {
  const long half = n1 / 2 + 1;
  std::vector<std::complex<double>> line;
  double p1[W];
  for (std::size_t j = j0; j < j1;) {
    const auto [e, b0, lo, hi, p2] = row_span<W>(coef, n1, n2, t1, t2, j, j1);
    line.assign(static_cast<std::size_t>(hi - lo + 1), std::complex<double>(0));
    for (int i2 = 0; i2 < W; ++i2) {
      const long l2 = wrap(b0 + i2, n2), m2 = wrap(-l2, n2);
      const std::complex<T>* row = Y + l2 * half;
      const std::complex<T>* mirror = Y + m2 * half;
      for (long x = lo; x <= hi; ++x) {
        const long l1 = wrap(x, n1);
        const std::complex<double> y = l1 < half ? std::complex<double>(row[l1])
                                                 : std::conj(std::complex<double>(mirror[n1 - l1]));
        line[x - lo] += p2[i2] * y;
      }
    }
    for (std::size_t k = j; k < e; ++k) {
      const long a0 = kernel_weights<W>(coef, t1[k] * n1, p1);
      const std::complex<double>* l = line.data() + (a0 - lo);
      std::complex<double> sum = 0;
      for (int i = 0; i < W; ++i) sum += p1[i] * l[i];
      out[k] = std::complex<T>(2.0 * sum);
    }
    j = e;
  }
}

template <typename T>
using SpreadNodes = void (*)(const double*, long, long, const double*, const double*,
                             const std::complex<T>*, std::size_t, std::size_t, std::complex<T>*);
template <typename T>
using InterpolateNodes = SpreadNodes<T>;

// The functions compiled for width w (2 to 16).
template <typename T>
std::pair<SpreadNodes<T>, InterpolateNodes<T>> node_functions(int w) {
  std::pair<SpreadNodes<T>, InterpolateNodes<T>> f{nullptr, nullptr};
  [&]<int... Ws>(std::integer_sequence<int, Ws...>) {
    ((w == Ws + 2 ? (f = {&spread_nodes<Ws + 2, T>, &interpolate_nodes<Ws + 2, T>}, 0) : 0), ...);
  }
  (std::make_integer_sequence<int, 15>{});
  return f;
}

}  // namespace

template <typename T>
template <typename P>
void ImageTransform<T>::forward(const double* t1, const double* t2, const std::complex<T>* c,
                                std::size_t n, P* pixels, int threads) const {
  threads = threads > 0 ? threads : hardware_threads();
  const long half = n1_ / 2 + 1, cells = n2_ * half;
  const int slots = static_cast<int>(std::min<std::size_t>(threads, std::max<std::size_t>(n, 1)));
  std::unique_ptr<Buffers> buffers = take(slots);
  auto& grids = buffers->grids;
  parallel_for(slots, slots, [&](std::int64_t s0, std::int64_t s1) {
    for (std::int64_t s = s0; s < s1; ++s) {
      std::complex<T>* G = grids[s].data();
      std::fill(G, G + cells, std::complex<T>(0));
      const std::size_t j0 = n * s / slots, j1 = n * (s + 1) / slots;
      node_functions<T>(w_).first(coef_.data(), n1_, n2_, t1, t2, c, j0, j1, G);
    }
  });
  for (int s = 1; s < slots; ++s)
    for (long i = 0; i < cells; ++i) grids[0][i] += grids[s][i];
  FftwArray<T>& real = buffers->real;
  {
    FftwThreads ft(threads);
    Fftw<T>::execute_c2r(c2r_->get(), grids[0].data(), real.data());
  }
  for (int b = 0; b < height_; ++b) {
    const T* row = real.data() + wrap(b - height_ / 2, n2_) * n1_;
    for (int a = 0; a < width_; ++a)
      pixels[static_cast<std::size_t>(b) * width_ + a] =
          static_cast<P>(row[wrap(a - width_ / 2, n1_)] * deconv1_[a] * deconv2_[b]);
  }
  give(std::move(buffers));
}

template <typename T>
template <typename P>
void ImageTransform<T>::adjoint(const P* pixels, const double* t1, const double* t2, std::size_t n,
                                std::complex<T>* c, int threads) const {
  threads = threads > 0 ? threads : hardware_threads();
  const long half = n1_ / 2 + 1;
  FftwArray<T> real(static_cast<std::size_t>(n2_) * n1_);
  std::fill(real.data(), real.data() + n2_ * n1_, T(0));
  for (int b = 0; b < height_; ++b) {
    T* row = real.data() + wrap(b - height_ / 2, n2_) * n1_;
    for (int a = 0; a < width_; ++a)
      row[wrap(a - width_ / 2, n1_)] = static_cast<T>(
          pixels[static_cast<std::size_t>(b) * width_ + a] * deconv1_[a] * deconv2_[b]);
  }
  FftwArray<std::complex<T>> Y(static_cast<std::size_t>(n2_) * half);
  {
    FftwThreads ft(threads);
    Fftw<T>::execute_r2c(r2c_->get(), real.data(), Y.data());
  }
  const auto interpolate = node_functions<T>(w_).second;
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    interpolate(coef_.data(), n1_, n2_, t1, t2, Y.data(), static_cast<std::size_t>(j0),
                static_cast<std::size_t>(j1), c);
  });
}

#define FVR_TRANSFORM(T) template class ImageTransform<T>;
FVR_FOR_EACH_PRECISION(FVR_TRANSFORM)
#undef FVR_TRANSFORM
#define FVR_IMAGE_TRANSFORM(T, P)                                                                \
  template void ImageTransform<T>::forward(const double*, const double*, const std::complex<T>*, \
                                           std::size_t, P*, int) const;                          \
  template void ImageTransform<T>::adjoint(const P*, const double*, const double*, std::size_t,  \
                                           std::complex<T>*, int) const;
FVR_FOR_EACH_PRECISION_AND_DATA(FVR_IMAGE_TRANSFORM)
#undef FVR_IMAGE_TRANSFORM

}  // namespace fvr::detail
