// The CTF's value and reach.
#include "fvr/ctf.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "fvr/error.h"
#include "util/fft_plans.h"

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
  t.cos_2azimuth = std::cos(2 * defocus_angle * kDegree);
  t.sin_2azimuth = std::sin(2 * defocus_angle * kDegree);
  return t;
}

double Ctf::Terms::phase(double kx, double ky) const {
  // df u2 = average u2 + deviation u2 cos(2 (angle(k) - azimuth)), the cosine expanded so
  // that no angle is computed: u2 cos(2 angle(k)) = kx^2 - ky^2, u2 sin(2 angle(k)) = 2 kx ky
  const double u2 = kx * kx + ky * ky;
  const double df_u2 =
      average * u2 + deviation * ((kx * kx - ky * ky) * cos_2azimuth + 2 * kx * ky * sin_2azimuth);
  return defocus_term * df_u2 + cs_term * u2 * u2 + offset;
}

double Ctf::Terms::value(double kx, double ky) const {
  return -std::sin(phase(kx, ky)) * envelope(kx * kx + ky * ky);
}

double Ctf::reach(double k_max) const {
  // |d phase / dk| / 2 pi <= lambda |df| k + Cs lambda^3 k^3 + the astigmatism's angular term
  // (|du - dv| lambda k)
  const double lambda = wavelength(), cs = spherical_aberration * 1e7;
  const double df = std::max(std::abs(defocus_u), std::abs(defocus_v));
  return lambda * (df + std::abs(defocus_u - defocus_v)) * k_max +
         cs * lambda * lambda * lambda * k_max * k_max * k_max;
}

namespace {

template <typename P>
void flip(const Ctf& ctf, int W, int H, double ps, P* pixels) {
  using detail::FftKind;
  const int half = W / 2 + 1;
  const std::size_t count = static_cast<std::size_t>(W) * H;
  detail::FftwArray<double> plane(count);
  std::copy(pixels, pixels + count, plane.data());
  detail::FftwArray<std::complex<double>> spectrum(static_cast<std::size_t>(H) * half);
  detail::fft_plan<double>(FftKind::r2c_2d, H, W)->execute_r2c(plane.data(), spectrum.data(), 1);
  // The signs on the half spectrum kx >= 0, the Nyquist row at +ky (where RELION's flip works):
  // a coefficient and its mirror must take the same sign for the image to stay real, so on the
  // columns that are their own mirror (kx = 0, and the Nyquist column of an even width) the rows
  // past H/2 take the sign of their mirror row's frequency
  const Ctf::Terms t = ctf.terms();
  for (int b = 0; b < H; ++b) {
    const double ky = (b <= H / 2 ? b : b - H) / (H * ps);
    for (int a = 0; a < half; ++a) {
      const bool own_mirror = a == 0 || 2 * a == W;
      const double y = own_mirror && b > H / 2 ? -ky : ky;
      if (t.value(a / (W * ps), y) < 0) spectrum[static_cast<std::size_t>(b) * half + a] *= -1.0;
    }
  }
  detail::fft_plan<double>(FftKind::c2r_2d, H, W)->execute_c2r(spectrum.data(), plane.data(), 1);
  for (std::size_t i = 0; i < count; ++i) pixels[i] = static_cast<P>(plane[i] / count);
}

}  // namespace

void phase_flip(const Ctf& ctf, int width, int height, double pixel_spacing, float* pixels) {
  flip(ctf, width, height, pixel_spacing, pixels);
}

void phase_flip(const Ctf& ctf, int width, int height, double pixel_spacing, double* pixels) {
  flip(ctf, width, height, pixel_spacing, pixels);
}

}  // namespace fvr
