// What ProjectOptions do to a view's slice: the checks of a request, and the band limit,
// taper and filter weights of progressive refinement and frequency-domain filtering. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <vector>

#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/view.h"
#include "view/slice_geometry.h"
#include "view/slice_lighting.h"

namespace fvr::detail {

// Filtering and progressive refinement: samples with |k1| > k1_limit or |k2| > k2_limit are
// zero; the others are weighted by taper1[k1] taper2[j] H(|eta|) when `weighted`.
struct SliceWeights {
  long k1_limit = 0, k2_limit = 0;
  bool weighted = false;
  FrequencyFilter filter;
  std::vector<double> taper1, taper2;
};

// Checks what a projection request asks for in itself (size, pixel spacing, options).
inline void check_request(const View& view, const ProjectOptions& opt) {
  if (view.width <= 0 || view.height <= 0) throw UsageError("image size must be at least 1x1");
  if (!(view.pixel_spacing > 0) || !std::isfinite(view.pixel_spacing))
    throw UsageError("pixel spacing must be positive");
  if (opt.level < 0 || opt.level > 8) throw UsageError("level must be between 0 and 8");
  if (!(opt.energy_threshold >= 0 && opt.energy_threshold < 1))
    throw UsageError("energy threshold must be in [0, 1)");
  check_lighting(opt.lighting);
  if (opt.lighting.active() && opt.energy_threshold > 0)
    throw UsageError("depth cueing and shading do not combine with energy thresholding");
  if (opt.ctf.enabled) opt.ctf.check();
  if (opt.derivative < 0 || opt.derivative > 2)
    throw UsageError("derivative must be 0 (none), 1 (along x) or 2 (along y)");
  if (opt.derivative != 0 && (opt.lighting.active() || opt.ctf.phase_flipped))
    throw UsageError("an image's derivative is not with depth cueing, shading or phase flipping");
}

// Bytes of a view's tables besides the slice itself: phases, tapers, statistics, the image.
inline double slice_table_bytes(const std::array<int, 2>& L, const View& view) {
  const double lines = L[0] / 2 + 1.0 + L[1];
  return lines * (sizeof(std::complex<double>) + sizeof(double)) + L[1] * 3.0 * sizeof(double) +
         static_cast<double>(view.width) * view.height * sizeof(float);
}

// The weights of ProjectOptions on a slice of this geometry: the level's band limit and
// taper, and the filter.
inline SliceWeights slice_weights(const SliceGeometry& g, const ProjectOptions& opt, double ps) {
  SliceWeights s;
  s.k1_limit = g.L1 / 2;
  s.k2_limit = g.L2 / 2;
  s.filter = opt.filter;
  s.weighted = opt.filter.active() || opt.level > 0;
  if (!s.weighted) return s;
  const double band = 1.0 / (2 * ps * std::ldexp(1.0, opt.level));  // half-width of the core
  s.taper1.resize(g.L1 / 2 + 1);
  s.taper2.resize(g.L2);
  for (long k = 0; k <= g.L1 / 2; ++k)
    s.taper1[k] = opt.level > 0 ? level_taper(k * g.d1 / band) : 1.0;
  for (long j = 0; j < g.L2; ++j) {
    const long k = j < g.L2 / 2 ? j : j - g.L2;
    s.taper2[j] = opt.level > 0 ? level_taper(k * g.d2 / band) : 1.0;
  }
  if (opt.level > 0) {
    s.k1_limit = std::min<long>(s.k1_limit, static_cast<long>(std::floor(band / g.d1)));
    s.k2_limit = std::min<long>(s.k2_limit, static_cast<long>(std::floor(band / g.d2)));
  }
  return s;
}

}  // namespace fvr::detail
