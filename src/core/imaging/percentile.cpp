// Percentiles by selection (nth_element), interpolated between order statistics.
#include "fvr/percentile.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "fvr/error.h"

namespace fvr {

namespace {

template <typename T>
std::vector<double> quantiles(std::span<const T> values, std::span<const double> p) {
  // Step 1: the finite values, a copy to reorder.
  std::vector<T> x;
  x.reserve(values.size());
  for (T v : values)
    if (std::isfinite(v)) x.push_back(v);
  // Step 2: each quantile by selection: the order statistic below p·(n − 1) and the smallest
  // value above it.
  std::vector<double> out;
  out.reserve(p.size());
  for (double q : p) {
    if (!(q >= 0 && q <= 1)) throw Error("a percentile must lie in [0, 1]");
    if (x.empty()) {
      out.push_back(0);
      continue;
    }
    const double pos = q * static_cast<double>(x.size() - 1);
    const auto k = static_cast<std::size_t>(std::floor(pos));
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(k), x.end());
    const double a = x[k];
    if (k + 1 >= x.size()) {
      out.push_back(a);
      continue;
    }
    const double b = *std::min_element(x.begin() + static_cast<std::ptrdiff_t>(k + 1), x.end());
    out.push_back(a + (pos - static_cast<double>(k)) * (b - a));
  }
  return out;
}

}  // namespace

std::vector<double> percentiles(std::span<const float> values, std::span<const double> p) {
  return quantiles(values, p);
}

std::vector<double> percentiles(std::span<const double> values, std::span<const double> p) {
  return quantiles(values, p);
}

std::pair<double, double> percentile_range(std::span<const float> values, double lo, double hi) {
  const bool any =
      std::any_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
  if (!any) return {0.0, 1.0};
  const double q[2] = {lo, hi};
  const std::vector<double> v = percentiles(values, q);
  const double low = v[0];
  double high = v[1];
  if (!(high > low)) high = low + std::max(std::abs(low), 1.0);
  return {low, high};
}

}  // namespace fvr
