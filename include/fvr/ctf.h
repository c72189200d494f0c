// The contrast transfer function of a transmission electron microscope in the weak-phase
// approximation, with RELION's definitions (docs/cryo-em.md): at spatial frequency k (cycles per
// world unit, Å⁻¹) along the image's x axis (columns) and y axis (rows, the top row first),
//   CTF(k) = sin(pi lambda df(k) |k|^2 - (pi / 2) Cs lambda^3 |k|^4 + K3 + phase_shift)
//            x exp(-B |k|^2 / 4)
// with df(k) = (du + dv) / 2 + (du - dv) / 2 cos(2 (angle(k) - defocus_angle)) (underfocus
// positive), lambda the relativistic electron wavelength of the voltage and K3 = atan(Q0 /
// sqrt(1 - Q0^2)) for amplitude contrast Q0. A projection with a CTF is the projection's 2-D
// spectrum times it, the image its continuous inverse transform (no periodic wrap). Images that
// were phase-flipped (RELION's rlnCtfDataArePhaseFlipped) are that image with its discrete
// Fourier transform on the box multiplied by the sign of the CTF there, as RELION flips them.
#pragma once

#include <cmath>
#include <cstddef>

namespace fvr {

struct Ctf {
  bool enabled = false;
  double defocus_u = 0, defocus_v = 0;  // Å, underfocus positive
  double defocus_angle = 0;             // degrees, from the image's x axis towards its y axis
  double voltage = 300;                 // kV
  double spherical_aberration = 2.7;    // mm
  double amplitude_contrast = 0.1;      // Q0, in [0, 1)
  double phase_shift = 0;               // degrees (a phase plate's)
  double bfactor = 0;                   // Å²
  bool phase_flipped = false;           // the images were phase-flipped after the CTF

  // fvr::UsageError for a value out of range (non-finite, a voltage or Cs not positive, Q0
  // outside [0, 1)).
  void check() const;
  double wavelength() const;  // Å
  // The CTF at frequency (kx, ky), cycles per Å.
  double value(double kx, double ky) const { return terms().value(kx, ky); }

  // The CTF's constants, worked out once for its values at many frequencies (a view's nodes).
  struct Terms {
    double defocus_term = 0, cs_term = 0, offset = 0, damping = 0;
    double average = 0, deviation = 0;  // Å
    double cos_2azimuth = 1, sin_2azimuth = 0;
    double value(double kx, double ky) const;
    // The value is -sin(phase) x envelope
    double phase(double kx, double ky) const;
    double envelope(double u2) const { return damping != 0 ? std::exp(damping * u2) : 1.0; }
  };
  Terms terms() const;
  // How far the CTF's point spread reaches (Å) for frequencies up to |k| <= k_max: the largest
  // |d phase / dk| / 2 pi, what it adds to a projection's extent.
  double reach(double k_max) const;
};

// Phase flipping: a width x height image (row-major, pixel_spacing Å) transformed on its own
// box, each coefficient times the sign of ctf (+1 at 0), transformed back. A real, symmetric
// operation (its own transpose and inverse).
void phase_flip(const Ctf& ctf, int width, int height, double pixel_spacing, float* pixels);
void phase_flip(const Ctf& ctf, int width, int height, double pixel_spacing, double* pixels);

}  // namespace fvr
