// The CTF's value and reach.
#include "fvr/ctf.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fvr/error.h"

namespace fvr {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegree = kPi / 180;

}  // namespace

void Ctf::check() const {
  for (double v : {defocus_u, defocus_v, defocus_angle, voltage, spherical_aberration,
                   amplitude_contrast, phase_shift, bfactor})
    if (!std::isfinite(v)) throw UsageError("the CTF's parameters must be finite");
  if (!(voltage > 0)) throw UsageError("the CTF's voltage must be positive");
  if (spherical_aberration < 0) throw UsageError("the CTF's Cs must be 0 or more");
  if (!(amplitude_contrast >= 0 && amplitude_contrast < 1))
    throw UsageError("the CTF's amplitude contrast must be in [0, 1)");
}

double Ctf::wavelength() const {
  const double v = voltage * 1e3;
  return 12.2643247 / std::sqrt(v * (1 + v * 0.978466e-6));
}

double Ctf::value(double kx, double ky) const {
  const double lambda = wavelength(), cs = spherical_aberration * 1e7;
  const double u2 = kx * kx + ky * ky;
  const double average = (defocus_u + defocus_v) / 2, deviation = (defocus_u - defocus_v) / 2;
  const double df =
      u2 > 0 ? average + deviation * std::cos(2 * (std::atan2(ky, kx) - defocus_angle * kDegree))
             : 0;
  const double k3 =
      std::atan(amplitude_contrast / std::sqrt(1 - amplitude_contrast * amplitude_contrast));
  const double phase = -kPi * lambda * df * u2 + kPi / 2 * cs * lambda * lambda * lambda * u2 * u2 -
                       k3 - phase_shift * kDegree;
  double c = -std::sin(phase);
  if (bfactor != 0) c *= std::exp(-bfactor / 4 * u2);
  return c;
}

double Ctf::reach(double k_max) const {
  // |d phase / dk| / 2 pi <= lambda |df| k + Cs lambda^3 k^3 + the astigmatism's angular term
  // (|du - dv| lambda k)
  const double lambda = wavelength(), cs = spherical_aberration * 1e7;
  const double df = std::max(std::abs(defocus_u), std::abs(defocus_v));
  return lambda * (df + std::abs(defocus_u - defocus_v)) * k_max +
         cs * lambda * lambda * lambda * k_max * k_max * k_max;
}

}  // namespace fvr
