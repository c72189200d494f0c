// From a view's nodes to its pixels and back: the 2-D type-1 non-uniform FFT (FINUFFT's
// scheme: spread onto a periodic grid twice the image's size with the "exponential of
// semicircle" kernel, one FFT, divide by the kernel's transform) and its exact adjoint.
// A plan: made once per image size and tolerance, applied from any thread. Internal.
//
//   pixel(a, b) = 2 Re sum_j c_j exp(2 pi i (t1_j (a - W/2) + t2_j (b - H/2)))
//
// for nodes t_j in cycles per pixel, |t_j| <= 1/2, that stand for the half plane t1 >= 0 (the
// other half their Hermitian mirror, so the image is real).
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "util/fft_plans.h"

namespace fvr::detail {

template <typename T>
class ImageTransform {
 public:
  // Plans the transforms (FFTW); throws fvr::Error when FFTW cannot.
  ImageTransform(int width, int height, double eps);

  // pixels: height rows of width (float or double).
  template <typename P>
  void forward(const double* t1, const double* t2, const std::complex<T>* c, std::size_t n,
               P* pixels, int threads) const;
  // The transpose under Re <c, d> and sum pixel * pixel: c_j = 2 sum_m D y(m) conj(A_mj).
  template <typename P>
  void adjoint(const P* pixels, const double* t1, const double* t2, std::size_t n,
               std::complex<T>* c, int threads) const;

  int spread_width() const { return w_; }
  std::array<long, 2> fine_size() const { return {n1_, n2_}; }
  // Bytes one application holds (its grids, for `threads` threads).
  static double bytes(int width, int height, double eps, int threads);

 private:
  // The grids of one application, reused: fresh pages cost more than the spreading
  struct Buffers {
    std::vector<FftwArray<std::complex<T>>> grids;  // one per thread
    FftwArray<T> real;
  };
  std::unique_ptr<Buffers> take(int slots) const;
  void give(std::unique_ptr<Buffers> b) const;
  double kernel(double z) const;
  int width_, height_, w_;
  double beta_;
  long n1_, n2_;
  std::vector<double> deconv1_, deconv2_;  // 1 / the kernel's transform at each pixel offset
  std::vector<double> coef_;  // (w + 2) powers x 16 lanes: each tap's polynomial (kernel_weights)
  std::shared_ptr<const Plan<T>> c2r_, r2c_;  // from the process's plan cache
  mutable std::mutex pool_mutex_;
  mutable std::vector<std::unique_ptr<Buffers>> pool_;
};

}  // namespace fvr::detail
