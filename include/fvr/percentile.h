// Percentiles of sample values: the one routine behind the PNG auto window, the colour map's
// range, the viewer's window presets and the benchmark's timing statistics.
#pragma once

#include <span>
#include <utility>
#include <vector>

namespace fvr {

// The p-quantiles (each p in [0, 1]) of the finite values, interpolated linearly between order
// statistics: position p·(n − 1) of the sorted values. NaN and infinite values are left out;
// with none left every quantile is 0. Throws fvr::Error for p outside [0, 1].
std::vector<double> percentiles(std::span<const float> values, std::span<const double> p);
std::vector<double> percentiles(std::span<const double> values, std::span<const double> p);

// The [lo, hi] quantiles of the finite values as a window of display or colour: hi > lo
// always (a flat or empty set gets lo + max(|lo|, 1), an empty one [0, 1]).
std::pair<double, double> percentile_range(std::span<const float> values, double lo = 0.005,
                                           double hi = 0.995);

}  // namespace fvr
