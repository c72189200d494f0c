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

Ctf::Terms Ctf::terms() const {
  const double lambda = wavelength(), cs = spherical_aberration * 1e7;
  Terms t;
  t.defocus_term = -kPi * lambda;
  t.cs_term = kPi / 2 * cs * lambda * lambda * lambda;
  t.offset =
      -std::atan(amplitude_contrast / std::sqrt(1 - amplitude_contrast * amplitude_contrast)) -
      phase_shift * kDegree;
  t.damping = -bfactor / 4;
  t.average = (defocus_u + defocus_v) / 2;
  t.deviation = (defocus_u - defocus_v) / 2;
  t.azimuth = defocus_angle * kDegree;
  return t;
}

double Ctf::Terms::value(double kx, double ky) const {
  const double u2 = kx * kx + ky * ky;
  const double df = u2 > 0 ? average + deviation * std::cos(2 * (std::atan2(ky, kx) - azimuth)) : 0;
  double c = -std::sin(defocus_term * df * u2 + cs_term * u2 * u2 + offset);
  if (damping != 0) c *= std::exp(damping * u2);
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
