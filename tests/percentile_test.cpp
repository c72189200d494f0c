// The one percentile routine: quantiles interpolated between order statistics, against closed
// forms (arithmetic sequences) and a sort-based reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "fvr/error.h"
#include "fvr/percentile.h"

using namespace fvr;

namespace {

// Quantile p of the values by sorting them all: position p (n - 1), linear in between.
double sorted_quantile(std::vector<double> x, double p) {
  std::sort(x.begin(), x.end());
  const double pos = p * (x.size() - 1);
  const auto k = static_cast<std::size_t>(pos);
  return k + 1 < x.size() ? x[k] + (pos - k) * (x[k + 1] - x[k]) : x[k];
}

}  // namespace

TEST(Percentile, ArithmeticSequence) {
  // 1, 2, ..., 101 shuffled: quantile p is 1 + 100 p exactly.
  std::vector<float> v(101);
  for (int i = 0; i < 101; ++i) v[i] = static_cast<float>(i + 1);
  std::shuffle(v.begin(), v.end(), std::mt19937(7));
  const double p[] = {0, 0.005, 0.1, 0.5, 0.6, 0.995, 1};
  const std::vector<double> q = percentiles(v, p);
  ASSERT_EQ(q.size(), 7u);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(q[i], 1 + 100 * p[i], 1e-12) << p[i];
  // Doubles: 10, 20, 30, 40 at p = 0.1 (position 0.3) and 0.9 (position 2.7).
  const std::vector<double> d = {40, 10, 30, 20};
  const double pd[] = {0.1, 0.9};
  const std::vector<double> qd = percentiles(d, pd);
  EXPECT_NEAR(qd[0], 13, 1e-12);
  EXPECT_NEAR(qd[1], 37, 1e-12);
}

TEST(Percentile, NonFiniteValuesAreLeftOut) {
  std::vector<float> v = {3, std::numeric_limits<float>::quiet_NaN(),
                          1, std::numeric_limits<float>::infinity(),
                          2, -std::numeric_limits<float>::infinity()};
  const double p[] = {0, 0.5, 0.75, 1};
  const std::vector<double> q = percentiles(v, p);
  EXPECT_EQ(q, (std::vector<double>{1, 2, 2.5, 3}));
  // Nothing finite: zeros; a window of [0, 1].
  const std::vector<float> none = {std::numeric_limits<float>::quiet_NaN()};
  EXPECT_EQ(percentiles(none, p), (std::vector<double>{0, 0, 0, 0}));
  EXPECT_EQ(percentile_range(none), (std::pair<double, double>{0, 1}));
  EXPECT_EQ(percentile_range(std::vector<float>{}), (std::pair<double, double>{0, 1}));
}

TEST(Percentile, RangeOfAFlatSetIsNotEmpty) {
  EXPECT_EQ(percentile_range(std::vector<float>{3, 3, 3}), (std::pair<double, double>{3, 6}));
  EXPECT_EQ(percentile_range(std::vector<float>{-5}), (std::pair<double, double>{-5, 0}));
  EXPECT_EQ(percentile_range(std::vector<float>{0, 0}), (std::pair<double, double>{0, 1}));
  EXPECT_EQ(percentile_range(std::vector<float>{0.25f, 0.25f}),
            (std::pair<double, double>{0.25, 1.25}));
}

TEST(Percentile, MatchesTheSortedReference) {
  std::mt19937 rng(1993);
  std::normal_distribution<float> n01;
  for (int n : {1, 2, 3, 10, 999, 4096}) {
    std::vector<float> v(n);
    for (float& x : v) x = n01(rng);
    const std::vector<double> ref(v.begin(), v.end());
    const double p[] = {0, 0.005, 0.01, 0.4, 0.5, 0.6, 0.995, 0.999, 1};
    const std::vector<double> q = percentiles(v, p);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(q[i], sorted_quantile(ref, p[i]), 1e-12) << n;
    const auto [lo, hi] = percentile_range(v);
    if (n > 1) {
      EXPECT_NEAR(lo, sorted_quantile(ref, 0.005), 1e-12);
      EXPECT_NEAR(hi, sorted_quantile(ref, 0.995), 1e-12);
    }
    EXPECT_GT(hi, lo);
  }
}

TEST(Percentile, OutsideZeroToOneIsRefused) {
  const std::vector<float> v = {1, 2};
  for (double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    const double p[] = {bad};
    EXPECT_THROW(percentiles(v, p), Error) << bad;
  }
}
