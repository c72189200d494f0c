#include "quadrature/image_transform.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fvr/error.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "quadrature/gauss_legendre.h"

namespace fvr::detail {

namespace {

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
  FftwArray<std::complex<T>> half(static_cast<std::size_t>(n2_) * (n1_ / 2 + 1));
  FftwArray<T> real(static_cast<std::size_t>(n2_) * n1_);
  c2r_ = Plan<T>("the image's transform",
                 [&] { return Fftw<T>::c2r_2d(int(n2_), int(n1_), half.data(), real.data()); });
  r2c_ = Plan<T>("the image's adjoint transform",
                 [&] { return Fftw<T>::r2c_2d(int(n2_), int(n1_), real.data(), half.data()); });
}

namespace {

// The footprint of a node at fine-grid position u along one axis: first index and weights.
template <typename K>
long footprint(double u, int w, const K& kernel, double* phi) {
  const long l0 = static_cast<long>(std::ceil(u - 0.5 * w));
  for (int i = 0; i < w; ++i) phi[i] = kernel(l0 + i - u);
  return l0;
}

inline long wrap(long l, long n) {
  l %= n;
  return l < 0 ? l + n : l;
}

}  // namespace

template <typename T>
template <typename P>
void ImageTransform<T>::forward(const double* t1, const double* t2, const std::complex<T>* c,
                                std::size_t n, P* pixels, int threads) const {
  threads = threads > 0 ? threads : hardware_threads();
  const long half = n1_ / 2 + 1, cells = n2_ * half;
  const int slots = static_cast<int>(std::min<std::size_t>(threads, std::max<std::size_t>(n, 1)));
  std::vector<FftwArray<std::complex<T>>> grids;
  for (int s = 0; s < slots; ++s) grids.emplace_back(static_cast<std::size_t>(cells));
  const auto k = [this](double z) { return kernel(z); };
  parallel_for(slots, slots, [&](std::int64_t s0, std::int64_t s1) {
    for (std::int64_t s = s0; s < s1; ++s) {
      std::complex<T>* G = grids[s].data();
      std::fill(G, G + cells, std::complex<T>(0));
      const std::size_t j0 = n * s / slots, j1 = n * (s + 1) / slots;
      double p1[16], p2[16];
      long d1[16], m1[16], d2[16], m2[16];
      for (std::size_t j = j0; j < j1; ++j) {
        // The node at t (value c) and its mirror at -t (value conj c) on the same taps negated,
        // so that the periodic grid is exactly Hermitian; each kept where it falls in the stored
        // half l1 in [0, n1/2]
        const long a0 = footprint(t1[j] * n1_, w_, k, p1), b0 = footprint(t2[j] * n2_, w_, k, p2);
        for (int i = 0; i < w_; ++i) {
          d1[i] = wrap(a0 + i, n1_);
          m1[i] = wrap(-(a0 + i), n1_);
          d2[i] = wrap(b0 + i, n2_);
          m2[i] = wrap(-(b0 + i), n2_);
        }
        const std::complex<T> z = c[j], zc = std::conj(c[j]);
        for (int i2 = 0; i2 < w_; ++i2) {
          std::complex<T>* row = G + d2[i2] * half;
          std::complex<T>* mirror = G + m2[i2] * half;
          const std::complex<T> zr = z * static_cast<T>(p2[i2]), zm = zc * static_cast<T>(p2[i2]);
          for (int i1 = 0; i1 < w_; ++i1) {
            if (d1[i1] < half) row[d1[i1]] += zr * static_cast<T>(p1[i1]);
            if (m1[i1] < half) mirror[m1[i1]] += zm * static_cast<T>(p1[i1]);
          }
        }
      }
    }
  });
  for (int s = 1; s < slots; ++s)
    for (long i = 0; i < cells; ++i) grids[0][i] += grids[s][i];
  FftwArray<T> real(static_cast<std::size_t>(n2_) * n1_);
  {
    FftwThreads ft(threads);
    Fftw<T>::execute_c2r(c2r_.get(), grids[0].data(), real.data());
  }
  for (int b = 0; b < height_; ++b) {
    const T* row = real.data() + wrap(b - height_ / 2, n2_) * n1_;
    for (int a = 0; a < width_; ++a)
      pixels[static_cast<std::size_t>(b) * width_ + a] =
          static_cast<P>(row[wrap(a - width_ / 2, n1_)] * deconv1_[a] * deconv2_[b]);
  }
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
    Fftw<T>::execute_r2c(r2c_.get(), real.data(), Y.data());
  }
  const auto k = [this](double z) { return kernel(z); };
  parallel_for(static_cast<std::int64_t>(n), threads, [&](std::int64_t j0, std::int64_t j1) {
    double p1[16], p2[16];
    for (std::int64_t j = j0; j < j1; ++j) {
      const long a0 = footprint(t1[j] * n1_, w_, k, p1), b0 = footprint(t2[j] * n2_, w_, k, p2);
      std::complex<double> sum = 0;
      for (int i2 = 0; i2 < w_; ++i2) {
        const long l2 = wrap(b0 + i2, n2_);
        std::complex<double> rs = 0;
        for (int i1 = 0; i1 < w_; ++i1) {
          const long l1 = wrap(a0 + i1, n1_);
          // Y(l) for l1 beyond the stored half is conj Y(-l) (the image is real)
          const std::complex<double> y =
              l1 < half ? std::complex<double>(Y[l2 * half + l1])
                        : std::conj(std::complex<double>(Y[wrap(-l2, n2_) * half + (n1_ - l1)]));
          rs += p1[i1] * y;
        }
        sum += p2[i2] * rs;
      }
      c[j] = std::complex<T>(2.0 * sum);
    }
  });
}

template class ImageTransform<float>;
template class ImageTransform<double>;
#define FVR_IMAGE_TRANSFORM(T, P)                                                                \
  template void ImageTransform<T>::forward(const double*, const double*, const std::complex<T>*, \
                                           std::size_t, P*, int) const;                          \
  template void ImageTransform<T>::adjoint(const P*, const double*, const double*, std::size_t,  \
                                           std::complex<T>*, int) const;
FVR_IMAGE_TRANSFORM(float, float)
FVR_IMAGE_TRANSFORM(float, double)
FVR_IMAGE_TRANSFORM(double, float)
FVR_IMAGE_TRANSFORM(double, double)
#undef FVR_IMAGE_TRANSFORM

}  // namespace fvr::detail
