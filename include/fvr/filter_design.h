// Resampling-filter design by projection onto convex sets (paper section 5.2.3).
#pragma once

#include <vector>

namespace fvr {

// A POCS filter: the kernel K(u) = sum_j cosines[j] cos(2 pi j u / period) for |u| <= width/2,
// zero outside. Designed by alternating two projections, starting from the Hamming-windowed
// sinc of the same width:
//   frequency (kernel) domain: finite support, K(u) = 0 for |u| > width/2;
//   spatial domain: confinement, K^(0) = 1 and K^(nu) = 0 for |nu| >= 1 - 1/(2 sigma), where
//   the nearest copy of the padded data cube begins (sigma = 1: the data cube itself),
// until the change of the residual (the distance between the two sets' points) falls below the
// threshold; it ends on the frequency-domain truncation.
struct PocsDesign {
  int width = 0;
  double oversampling = 1;  // sigma = 1 + zero padding
  double period = 64;       // of the cosine series, in grid samples
  std::vector<double> cosines;
  std::vector<double> residuals;  // per iteration, relative to the start
  int iterations = 0;
};

// Deterministic; throws fvr::UsageError for width < 2 or > 16, oversampling < 1, iterations < 1.
PocsDesign design_pocs(int width, double oversampling, int max_iterations = 20000,
                       double threshold = 1e-9);

}  // namespace fvr
