// The resampling kernels: nearest, trilinear, Hamming-windowed sinc, Kaiser-Bessel.
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>

#include "fvr/error.h"
#include "fvr/filter_design.h"
#include "fvr/kernel.h"

namespace fvr {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kHammingAlpha = 0.54348;  // the paper's section 5.2.2

double sinc(double x) {
  return x == 0 ? 1.0 : std::sin(kPi * x) / (kPi * x);
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(n, 0);
  w.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
}

}  // namespace

std::string to_string(KernelType type) {
  switch (type) {
    case KernelType::nearest:
      return "nearest";
    case KernelType::trilinear:
      return "trilinear";
    case KernelType::hamming_sinc:
      return "hamming-sinc";
    case KernelType::kaiser_bessel:
      return "kaiser-bessel";
    case KernelType::pocs:
      return "pocs";
  }
  return "?";
}

KernelType parse_kernel_type(const std::string& name) {
  for (auto t : {KernelType::nearest, KernelType::trilinear, KernelType::hamming_sinc,
                 KernelType::kaiser_bessel, KernelType::pocs})
    if (name == to_string(t)) return t;
  throw UsageError("unknown kernel '" + name +
                   "' (choose nearest, trilinear, hamming-sinc, kaiser-bessel or pocs)");
}

int Kernel::default_width(KernelType type) {
  switch (type) {
    case KernelType::nearest:
      return 1;
    case KernelType::trilinear:
      return 2;
    case KernelType::hamming_sinc:
      return 4;
    case KernelType::kaiser_bessel:
      return 5;
    case KernelType::pocs:
      return 4;
  }
  return 5;
}

double kaiser_bessel_beta(int width, double sigma) {
  const double r = (width / sigma) * (sigma - 0.5);
  return kPi * std::sqrt(std::max(r * r - 0.8, 0.25));
}

Kernel::Kernel(KernelType type, int width, double oversampling) : type_(type), width_(width) {
  const auto bad_width = [&](const char* allowed) {
    throw UsageError("kernel " + to_string(type) + " does not support width " +
                     std::to_string(width) + " (" + allowed + ")");
  };
  switch (type) {
    case KernelType::nearest:
      if (width != 1) bad_width("its width is 1");
      break;
    case KernelType::trilinear:
      if (width != 2) bad_width("its width is 2");
      break;
    case KernelType::hamming_sinc:
    case KernelType::kaiser_bessel:
    case KernelType::pocs:
      if (width < 2 || width > 16) bad_width("widths 2 to 16");
      break;
  }
  if (!(oversampling >= 1) || !std::isfinite(oversampling))
    throw UsageError("oversampling (padding factor) must be at least 1");
  if (type == KernelType::kaiser_bessel) {
    beta_ = kaiser_bessel_beta(width, oversampling);
    i0_beta_ = std::cyl_bessel_i(0.0, beta_);
  }
  if (type == KernelType::pocs) {
    // Designed once per (width, oversampling) and kept
    static std::mutex mutex;
    static std::map<std::pair<int, double>, PocsDesign> designs;
    std::lock_guard lock(mutex);
    auto it = designs.find({width, oversampling});
    if (it == designs.end())
      it = designs.emplace(std::pair{width, oversampling}, design_pocs(width, oversampling)).first;
    period_ = it->second.period;
    cosines_ = it->second.cosines;
  }
  precise_ = fit_polynomials(1e-12);
  fast_ = fit_polynomials(3e-8);
}

std::string Kernel::name() const {
  std::string s = to_string(type_) + " w=" + std::to_string(width_);
  if (type_ == KernelType::kaiser_bessel) {
    char b[32];
    std::snprintf(b, sizeof b, " beta=%.2f", beta_);
    s += b;
  }
  return s;
}

Kernel Kernel::from_cosines(int width, double oversampling, double period,
                            std::vector<double> cosines) {
  if (cosines.empty() || !(period > 0)) throw UsageError("a POCS filter needs its cosine series");
  Kernel k(KernelType::hamming_sinc, width, oversampling);  // validates width and oversampling
  k.type_ = KernelType::pocs;
  k.period_ = period;
  k.cosines_ = std::move(cosines);
  k.precise_ = k.fit_polynomials(1e-12);
  k.fast_ = k.fit_polynomials(3e-8);
  return k;
}

double Kernel::operator()(double u) const {
  const double a = std::abs(u), half = 0.5 * width_;
  if (a > half) return 0;
  switch (type_) {
    case KernelType::pocs: {
      double sum = 0;
      for (std::size_t j = 0; j < cosines_.size(); ++j)
        sum += cosines_[j] * std::cos(2 * kPi * static_cast<double>(j) * u / period_);
      return sum;
    }
    case KernelType::nearest:
      return 1;
    case KernelType::trilinear:
      return 1 - a;
    case KernelType::hamming_sinc:
      return sinc(u) * (kHammingAlpha + (1 - kHammingAlpha) * std::cos(2 * kPi * u / width_));
    case KernelType::kaiser_bessel: {
      const double r = a / half;
      return std::cyl_bessel_i(0.0, beta_ * std::sqrt(std::max(0.0, 1 - r * r))) / i0_beta_;
    }
  }
  return 0;
}

double Kernel::spatial(double nu) const {
  switch (type_) {
    case KernelType::nearest:
      return sinc(nu);
    case KernelType::trilinear:
      return sinc(nu) * sinc(nu);
    case KernelType::kaiser_bessel: {
      // Fourier pair of the Kaiser-Bessel window of length w: w sinh(z)/z / I0(beta),
      // z = sqrt(beta^2 - (pi w nu)^2) (sin for imaginary z).
      const double q = beta_ * beta_ - std::pow(kPi * width_ * nu, 2);
      double f;
      if (q > 1e-12)
        f = std::sinh(std::sqrt(q)) / std::sqrt(q);
      else if (q < -1e-12)
        f = std::sin(std::sqrt(-q)) / std::sqrt(-q);
      else
        f = 1;
      return width_ * f / i0_beta_;
    }
    case KernelType::hamming_sinc:
    case KernelType::pocs: {
      // Gauss-Legendre on each unit interval of the support (the integrand is smooth there).
      static thread_local std::vector<double> x, w;
      if (x.empty()) gauss_legendre(24, x, w);
      double sum = 0;
      for (int j = 0; j < width_; ++j) {
        const double a = -0.5 * width_ + j;
        for (std::size_t q = 0; q < x.size(); ++q) {
          const double u = a + 0.5 * (x[q] + 1);
          sum += 0.5 * w[q] * (*this)(u)*std::cos(2 * kPi * nu * u);
        }
      }
      return sum;
    }
  }
  return 0;
}

Kernel::Polynomials Kernel::fit_polynomials(double tolerance) const {
  // Chebyshev interpolation of each tap's weight on s in [-1, 1], converted to monomials in s;
  // the degree grows until the fit is within `tolerance` of the kernel's peak.
  const auto tap_arg = [&](int t, double s) { return 0.5 * (s + 1) + 0.5 * width_ - 1 - t; };
  Polynomials fit;
  for (int degree = (type_ == KernelType::nearest ? 0 : 1); degree <= 24; ++degree) {
    const int n = degree + 1;
    std::vector<double> coef(static_cast<std::size_t>(width_) * n, 0.0);
    for (int t = 0; t < width_; ++t) {
      // Chebyshev coefficients from values at the Chebyshev nodes.
      std::vector<double> c(n, 0.0);
      for (int j = 0; j < n; ++j) {
        const double theta = kPi * (j + 0.5) / n, v = (*this)(tap_arg(t, std::cos(theta)));
        for (int k = 0; k < n; ++k) c[k] += 2.0 / n * v * std::cos(k * theta);
      }
      c[0] *= 0.5;
      // Sum c_k T_k(s) into monomials using T_{k+1} = 2 s T_k - T_{k-1}.
      std::vector<double> tkm1(n, 0.0), tk(n, 0.0), tkp1(n, 0.0);
      tkm1[0] = 1;
      if (n > 1) tk[1] = 1;
      for (int k = 0; k < n; ++k) {
        const std::vector<double>& tcur = k == 0 ? tkm1 : tk;
        for (int p = 0; p < n; ++p) coef[t * n + p] += c[k] * tcur[p];
        if (k >= 1 && k + 1 < n) {
          for (int p = 0; p < n; ++p) tkp1[p] = (p > 0 ? 2 * tk[p - 1] : 0) - tkm1[p];
          tkm1 = tk;
          tk = tkp1;
        }
      }
    }
    // Check the fit between the nodes.
    double err = 0;
    for (int t = 0; t < width_; ++t)
      for (int j = 0; j <= 200; ++j) {
        const double s = -1 + 2.0 * j / 200 * (1 - 1e-12) + 1e-12;
        double v = 0;
        for (int p = degree; p >= 0; --p) v = v * s + coef[t * n + p];
        err = std::max(err, std::abs(v - (*this)(tap_arg(t, s))));
      }
    fit.degree = degree;
    fit.by_tap = std::move(coef);
    if (err < tolerance) break;
  }
  fit.by_power.resize(fit.by_tap.size());
  for (int t = 0; t < width_; ++t)
    for (int p = 0; p <= fit.degree; ++p)
      fit.by_power[static_cast<std::size_t>(p) * width_ + t] = fit.by_tap[t * (fit.degree + 1) + p];
  return fit;
}

long Kernel::taps(double u, double* weights) const {
  const long m0 = static_cast<long>(std::ceil(u - 0.5 * width_));
  const double s = 2 * (u - m0 - (0.5 * width_ - 1)) - 1;
  const int degree = precise_.degree, n = degree + 1;
  for (int t = 0; t < width_; ++t) {
    const double* c = &precise_.by_tap[static_cast<std::size_t>(t) * n];
    double v = c[degree];
    for (int p = degree - 1; p >= 0; --p) v = v * s + c[p];
    weights[t] = v;
  }
  return m0;
}

}  // namespace fvr
