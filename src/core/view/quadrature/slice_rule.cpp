#include "view/quadrature/slice_rule.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "view/quadrature/gauss_legendre.h"

namespace fvr::detail {

namespace {

// The region's row at height k2 (strictly between two vertex heights): its ends.
std::pair<double, double> row_ends(const std::vector<Point2>& poly, double k2) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2 p = poly[i], q = poly[(i + 1) % poly.size()];
    if (p.k2 == q.k2 || (p.k2 - k2) * (q.k2 - k2) > 0) continue;
    const double x = p.k1 + (k2 - p.k2) / (q.k2 - p.k2) * (q.k1 - p.k1);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  return {lo, hi};
}

// Visits every band (h0, h1) with its outer node count, then every row with its ends and count.
template <typename Band, typename Row>
void for_each_row(const SliceRegion& region, double eps, Band band, Row row) {
  const auto& poly = region.vertices;
  if (poly.empty()) return;
  std::vector<double> heights;
  for (const Point2& p : poly) heights.push_back(p.k2);
  std::sort(heights.begin(), heights.end());
  const double span = heights.back() - heights.front();
  for (std::size_t b = 0; b + 1 < heights.size(); ++b) {
    const double h0 = heights[b], h1 = heights[b + 1];
    if (!(h1 - h0 > 1e-13 * span)) continue;
    // The band's edges are straight: their slopes from two rows inside it
    const double m = 0.5 * (h0 + h1), d = 0.25 * (h1 - h0);
    const auto [l0, r0] = row_ends(poly, m - d);
    const auto [l1, r1] = row_ends(poly, m + d);
    const double slope = std::max(std::abs(l1 - l0), std::abs(r1 - r0)) / (2 * d);
    const double bandwidth = region.band2 + slope * region.band1;
    const int n2 = gauss_count(std::numbers::pi * bandwidth * (h1 - h0), eps);
    band(n2);
    const GaussLegendre& outer = gauss_legendre(n2);
    for (int i = 0; i < n2; ++i) {
      const double k2 = m + 0.5 * (h1 - h0) * outer.nodes[i];
      const auto [l, r] = row_ends(poly, k2);
      const int n1 = gauss_count(std::numbers::pi * region.band1 * (r - l), eps);
      row(k2, 0.5 * (h1 - h0) * outer.weights[i], l, r, n1);
    }
  }
}

}  // namespace

void append_slice_rule(const SliceRegion& region, double eps, SliceRule& rule) {
  for_each_row(
      region, eps, [](int) {},
      [&](double k2, double w2, double l, double r, int n1) {
        const GaussLegendre& inner = gauss_legendre(n1);
        const double c = 0.5 * (l + r), h = 0.5 * (r - l);
        const std::size_t at = rule.k1.size();
        rule.k1.resize(at + n1);
        rule.k2.resize(at + n1, k2);
        rule.weight.resize(at + n1);
        for (int i = 0; i < n1; ++i) {
          rule.k1[at + i] = c + h * inner.nodes[i];
          rule.weight[at + i] = w2 * h * inner.weights[i];
        }
      });
}

SliceRule slice_rule(const SliceRegion& region, double eps) {
  SliceRule rule;
  const std::size_t n = slice_rule_size(region, eps);
  rule.k1.reserve(n);
  rule.k2.reserve(n);
  rule.weight.reserve(n);
  append_slice_rule(region, eps, rule);
  return rule;
}

double slice_rule_bound(const SliceRegion& region, double eps) {
  const auto& poly = region.vertices;
  if (poly.empty()) return 0;
  std::vector<double> heights;
  for (const Point2& p : poly) heights.push_back(p.k2);
  std::sort(heights.begin(), heights.end());
  const double span = heights.back() - heights.front();
  double n = 0;
  for (std::size_t b = 0; b + 1 < heights.size(); ++b) {
    const double h0 = heights[b], h1 = heights[b + 1];
    if (!(h1 - h0 > 1e-13 * span)) continue;
    // A band's row length is linear in k2: longest at an end (just inside)
    const double d = 1e-9 * (h1 - h0);
    const auto [l0, r0] = row_ends(poly, h0 + d);
    const auto [l1, r1] = row_ends(poly, h1 - d);
    const double slope = std::max(std::abs(l1 - l0), std::abs(r1 - r0)) / (h1 - h0 - 2 * d);
    const double longest = std::max(r0 - l0, r1 - l1);
    n += static_cast<double>(gauss_count(
             std::numbers::pi * (region.band2 + slope * region.band1) * (h1 - h0), eps)) *
         gauss_count(std::numbers::pi * region.band1 * longest, eps);
  }
  return n;
}

std::size_t slice_rule_size(const SliceRegion& region, double eps) {
  std::size_t n = 0;
  for_each_row(
      region, eps, [](int) {}, [&](double, double, double, double, int n1) { n += n1; });
  return n;
}

}  // namespace fvr::detail
