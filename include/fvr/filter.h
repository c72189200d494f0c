// Frequency-domain filters and progressive refinement, applied to the slice samples of a view
// (paper section 7). Frequencies are in cycles per world unit.
#pragma once

#include <cstddef>
#include <string>

#include "fvr/lighting.h"

namespace fvr {

// A radial filter H(rho) of the projection's spectrum, rho = |eta|. Every roll-off is the
// Gaussian G_F(rho) = exp(-ln 2 (rho / F)^2), one half at the cut-off F (a spatial Gaussian of
// standard deviation sqrt(ln 2 / 2) / (pi F)):
//   lowpass:F          H = G_F
//   highpass:F         H = 1 - G_F
//   bandpass:F1,F2     H = G_F2 - G_F1          (F1 < F2)
//   highboost:GAIN,F   H = 1 + GAIN (1 - G_F)   (sharpening)
struct FrequencyFilter {
  enum class Kind { none, lowpass, highpass, bandpass, highboost };
  Kind kind = Kind::none;
  double f1 = 0, f2 = 0, gain = 0;

  double response(double rho) const;
  bool active() const { return kind != Kind::none; }
  std::string describe() const;

  // Parses the forms above; `default_cut` is used for highboost:GAIN without F (0: left for
  // fvr::Renderer to set from the volume). Throws fvr::UsageError, "filter 'TEXT' ..." saying
  // what is wrong and the forms, for anything else.
  static FrequencyFilter parse(const std::string& text, double default_cut);
};

// The Gaussian roll-off G_F.
double gaussian_rolloff(double rho, double cut);

// Progressive refinement (section 7): level L resamples only the central 1/2^L of the image's
// band in each axis, so a view costs about 4^-L of the full one, and returns the full-size
// image band-limited to that core. The band edge is a raised-cosine taper over the outer 40%
// of the core, T(x) = 1 for x <= 0.6, (1 + cos(pi (x - 0.6) / 0.4)) / 2 up to x = 1, with x
// the frequency over the core's half-width, applied separably along the two image axes.
double level_taper(double x);

}  // namespace fvr
