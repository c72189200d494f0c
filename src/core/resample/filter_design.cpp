// POCS filter design on a fine sampling of the kernel (16 samples per grid unit, period 64).
#include "fvr/filter_design.h"

#include <fftw3.h>

#include <cmath>
#include <numbers>

#include "fvr/error.h"
#include "fvr/kernel.h"
#include "util/fft.h"

namespace fvr {

PocsDesign design_pocs(int width, double oversampling, int max_iterations, double threshold) {
  if (width < 2 || width > 16) throw UsageError("POCS filter width must be 2 to 16");
  if (!(oversampling >= 1)) throw UsageError("POCS filter padding must be at least 0");
  if (max_iterations < 1) throw UsageError("POCS needs at least one iteration");
  PocsDesign d;
  d.width = width;
  d.oversampling = oversampling;
  constexpr int kPerUnit = 16;
  const int n = static_cast<int>(d.period) * kPerUnit;  // samples u_i = i / 16, i in [-n/2, n/2)
  const double h = 1.0 / kPerUnit;
  const int stop = static_cast<int>(std::ceil((1 - 0.5 / oversampling) * d.period - 1e-9));
  // Even sequences: store i >= 0 only. Both transforms are DCT-I (FFTW REDFT00) of the
  // half + 1 samples: K^(nu_j) = h sum_i K(u_i) cos(2 pi nu_j u_i) over the full period, and
  // K(u_i) = (1 / period) sum_j K^(nu_j) cos(...).
  const int half = n / 2;
  std::vector<double> k(half + 1), spectrum(half + 1);
  // Tiny 1-D transforms: executed on the calling thread alone
  const detail::Plan<double> to_spectrum("the filter's cosine transform", [&] {
    return fftw_plan_r2r_1d(half + 1, k.data(), spectrum.data(), FFTW_REDFT00, FFTW_ESTIMATE);
  });
  const detail::Plan<double> to_kernel("the filter's inverse cosine transform", [&] {
    return fftw_plan_r2r_1d(half + 1, spectrum.data(), k.data(), FFTW_REDFT00, FFTW_ESTIMATE);
  });
  const auto forward = [&] {
    to_spectrum.execute(1);
    for (double& v : spectrum) v *= h;
  };
  const auto inverse = [&] {
    to_kernel.execute(1);
    for (double& v : k) v /= d.period;
  };
  const auto support = [&] {
    for (int i = 0; i <= half; ++i)
      if (i * h > 0.5 * width + 1e-12) k[i] = 0;
  };
  // Start: the Hamming-windowed sinc of the same width
  const Kernel start(KernelType::hamming_sinc, width, 2.0);
  for (int i = 0; i <= half; ++i) k[i] = start(i * h);
  // Alternate: spatial confinement, then finite support
  double first = 0, last = 0;
  for (int it = 0; it < max_iterations; ++it) {
    forward();
    for (int j = stop; j <= half; ++j) spectrum[j] = 0;
    spectrum[0] = 1;  // the affine set K^(0) = 1, K^(nu >= stop) = 0
    inverse();
    const std::vector<double> confined = k;
    support();
    double r = 0;
    for (int i = 0; i <= half; ++i) r += (i == 0 ? 1 : 2) * std::pow(confined[i] - k[i], 2);
    r = std::sqrt(r);
    if (it == 0) first = r > 0 ? r : 1;
    d.residuals.push_back(r / first);
    d.iterations = it + 1;
    if (it > 0 && std::abs(last - r) < threshold * first) break;
    last = r;
  }
  // The kernel: the last confined (band-limited) series, truncated to the support
  forward();
  const double dc = spectrum[0];
  for (int j = stop; j <= half; ++j) spectrum[j] = 0;
  d.cosines.assign(stop, 0.0);
  for (int j = 0; j < stop; ++j) d.cosines[j] = (j == 0 ? 1.0 : 2.0) * spectrum[j] / dc / d.period;
  return d;
}

}  // namespace fvr
