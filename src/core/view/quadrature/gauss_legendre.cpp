#include "view/quadrature/gauss_legendre.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>

#include "util/check.h"

namespace fvr::detail {

namespace {

// P_n(x) and P_n'(x) by the three-term recurrence.
std::pair<double, double> legendre(int n, double x) {
  double p0 = 1, p1 = x;
  if (n == 0) return {1, 0};
  for (int k = 2; k <= n; ++k) {
    const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  return {p1, n * (x * p1 - p0) / (x * x - 1)};
}

GaussLegendre compute(int n) {
  GaussLegendre g;
  g.nodes.resize(n);
  g.weights.resize(n);
  // Newton's iteration from Tricomi's approximation of the k-th root; the roots are symmetric
  for (int k = 0; k < (n + 1) / 2; ++k) {
    double x = std::cos(std::numbers::pi * (k + 0.75) / (n + 0.5));
    double dp = 1;
    for (int it = 0; it < 100; ++it) {
      const auto [p, d] = legendre(n, x);
      const double dx = p / d;
      x -= dx;
      dp = d;
      if (std::abs(dx) < 1e-16) break;
    }
    dp = legendre(n, x).second;
    const double w = 2 / ((1 - x * x) * dp * dp);
    g.nodes[n - 1 - k] = x;
    g.nodes[k] = -x;
    g.weights[k] = g.weights[n - 1 - k] = w;
  }
  if (n % 2 == 1) g.nodes[n / 2] = 0;
  return g;
}

}  // namespace

const GaussLegendre& gauss_legendre(int n) {
  FVR_CHECK(n >= 1, "Gauss-Legendre rule of " << n << " nodes");
  // Looked up once per row of every view: the rules made so far are read without the lock
  constexpr int kFast = 1 << 14;
  static std::array<std::atomic<const GaussLegendre*>, kFast> fast{};
  if (n < kFast)
    if (const GaussLegendre* g = fast[n].load(std::memory_order_acquire)) return *g;
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<GaussLegendre>> rules;
  std::lock_guard lock(mutex);
  auto& rule = rules[n];
  if (!rule) rule = std::make_unique<GaussLegendre>(compute(n));
  if (n < kFast) fast[n].store(rule.get(), std::memory_order_release);
  return *rule;
}

int gauss_count(double omega, double eps) {
  const double digits = std::max(1.0, -std::log10(eps));
  omega = std::max(0.0, omega);
  const double n = omega / 2 + (0.6 + 0.32 * digits) * std::cbrt(omega) + 2 + digits / 4;
  // Rounded up to a multiple of 2^(floor(log2 n) - 5), at most 3 % more nodes: views share a few
  // hundred rules (each costs O(n^2) to make once) instead of one per count
  int count = std::max(1, static_cast<int>(std::ceil(n)));
  const int step = count >= 64 ? 1 << (static_cast<int>(std::log2(count)) - 5) : 1;
  return (count + step - 1) / step * step;
}

}  // namespace fvr::detail
