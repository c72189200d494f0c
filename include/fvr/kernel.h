// Kernel: the resampling filter that interpolates the volume's spectrum onto the slice.
//
// A kernel K(u) is a real, even function of the offset u from a spectrum sample, in units of
// the padded spectrum's grid spacing, zero for |u| > width/2. Its spatial response
// K^(nu) = integral K(u) cos(2 pi nu u) du (nu in cycles per padded-grid sample) is what
// interpolation multiplies the volume by; premultiplication divides it out beforehand.
#pragma once

#include <string>
#include <vector>

namespace fvr {

enum class KernelType { nearest, trilinear, hamming_sinc, kaiser_bessel, pocs };

// "nearest", "trilinear", "hamming-sinc", "kaiser-bessel", "pocs".
std::string to_string(KernelType type);
// Inverse of to_string; throws fvr::UsageError for an unknown name.
KernelType parse_kernel_type(const std::string& name);

class Kernel {
 public:
  // `oversampling` is the padding factor sigma (padded size / volume size); Kaiser-Bessel
  // derives its shape parameter beta from it. Throws fvr::UsageError for a width the kernel
  // does not support (nearest: 1, trilinear: 2, hamming-sinc: 2..16, kaiser-bessel: 2..16).
  // A pocs kernel is designed for the width and oversampling (filter_design.h), once per pair.
  Kernel(KernelType type, int width, double oversampling);
  // A POCS kernel from its cosine series (a designed filter read back from a file).
  static Kernel from_cosines(int width, double oversampling, double period,
                             std::vector<double> cosines);

  KernelType type() const { return type_; }
  double period() const { return period_; }
  const std::vector<double>& cosines() const { return cosines_; }
  int width() const { return width_; }
  double beta() const { return beta_; }  // Kaiser-Bessel only
  std::string name() const;              // e.g. "kaiser-bessel w=4 beta=9.0"

  // K(u): zero outside |u| <= width/2.
  double operator()(double u) const;
  // Spatial response K^(nu), in closed form where there is one, otherwise by Gauss-Legendre
  // quadrature of the kernel over its support.
  double spatial(double nu) const;

  // Piecewise-polynomial form used on the hot path. The taps of a sample at grid coordinate u
  // are m0 + t, t = 0..width-1, with m0 = ceil(u - width/2); with x = u - m0 - (width/2 - 1)
  // in (0, 1] and s = 2x - 1 in (-1, 1], tap t has weight sum_p coef(t, p) s^p.
  struct Polynomials {
    int degree = 0;
    std::vector<double> by_tap;    // [t * (degree + 1) + p]
    std::vector<double> by_power;  // [p * width + t] (for evaluating all taps at once)
  };
  // Fitted to 1e-12 of the kernel's peak (double precision work) or to 3e-8 (float work,
  // a lower degree).
  const Polynomials& polynomials(bool single_precision = false) const {
    return single_precision ? fast_ : precise_;
  }
  int degree() const { return precise_.degree; }
  const std::vector<double>& coefficients() const { return precise_.by_tap; }
  // Evaluates the `width` tap weights of a sample at grid coordinate u; returns m0.
  long taps(double u, double* weights) const;

  // The default width of each kernel.
  static int default_width(KernelType type);

 private:
  Polynomials fit_polynomials(double tolerance) const;

  KernelType type_;
  int width_;
  double beta_ = 0;
  double i0_beta_ = 1;
  Polynomials precise_, fast_;
  double period_ = 0;            // pocs: the cosine series
  std::vector<double> cosines_;  // pocs
};

// Kaiser-Bessel shape parameter for a width and oversampling (Beatty, Nishimura, Pauly 2005).
double kaiser_bessel_beta(int width, double oversampling);

}  // namespace fvr
