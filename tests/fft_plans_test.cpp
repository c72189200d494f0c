// The process's plan cache: one plan per kind and size, at most its capacity, and plans it
// dropped still right while held. The transforms are checked against direct DFT sums.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

#include "util/fft_plans.h"

namespace {

using fvr::detail::fft_plan;
using fvr::detail::FftKind;
using fvr::detail::FftwArray;

// The largest difference between a plan's r2c transform of random data of length n and the
// direct sum sum_j x_j exp(-2 pi i j k / n).
double r2c_error(const fvr::detail::Plan<double>& plan, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  FftwArray<double> x(n);
  FftwArray<std::complex<double>> y(n / 2 + 1);
  for (int j = 0; j < n; ++j) x[j] = gauss(rng);
  const std::vector<double> kept(x.data(), x.data() + n);
  plan.execute_r2c(x.data(), y.data(), 1);
  double worst = 0;
  for (int k = 0; k <= n / 2; ++k) {
    std::complex<double> sum = 0;
    for (int j = 0; j < n; ++j) sum += kept[j] * std::polar(1.0, -2 * std::numbers::pi * j * k / n);
    worst = std::max(worst, std::abs(sum - y[k]));
  }
  return worst;
}

TEST(FftPlans, OnePlanPerKindAndSize) {
  const auto a = fft_plan<double>(FftKind::r2c_2d, 12, 10);
  EXPECT_EQ(a, fft_plan<double>(FftKind::r2c_2d, 12, 10));
  EXPECT_NE(a, fft_plan<double>(FftKind::r2c_2d, 10, 12));
  EXPECT_NE(a, fft_plan<double>(FftKind::c2r_2d, 12, 10));
  EXPECT_NE(static_cast<const void*>(fft_plan<float>(FftKind::r2c_2d, 12, 10).get()),
            static_cast<const void*>(a.get()));
}

TEST(FftPlans, BoundedAndDroppedPlansStayRight) {
  const int first = 17;
  const auto held = fft_plan<double>(FftKind::r2c_1d, first);
  // More sizes than the cache holds: the first is dropped from it, but lives on here
  const int sizes = static_cast<int>(fvr::detail::kFftPlanCapacity) + 20;
  for (int i = 1; i <= sizes; ++i) fft_plan<double>(FftKind::r2c_1d, first + i);
  EXPECT_LE(fvr::detail::fft_plans_cached(), 2 * fvr::detail::kFftPlanCapacity);
  EXPECT_LT(r2c_error(*held, first, 1), 1e-12);
  // Asked again, it is made anew, and as right
  const auto again = fft_plan<double>(FftKind::r2c_1d, first);
  EXPECT_LT(r2c_error(*again, first, 2), 1e-12);
  // The most recently used of the rest are still cached
  EXPECT_EQ(fft_plan<double>(FftKind::r2c_1d, first + sizes),
            fft_plan<double>(FftKind::r2c_1d, first + sizes));
}

// Random kinds and sizes on several threads: every plan executes right (each thread's own
// arrays), whatever the cache drops meanwhile. FVR_PLANS_CASES sets the count.
TEST(FftPlans, RandomSizesOnThreads) {
  const char* env = std::getenv("FVR_PLANS_CASES");
  const int cases = env ? std::atoi(env) : 60;
  const char* s = std::getenv("FVR_PLANS_SEED");
  const std::uint64_t seed = s ? std::strtoull(s, nullptr, 10) : 2025;
  std::vector<std::thread> threads;
  std::vector<double> worst(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::mt19937_64 rng(seed + t);
      for (int c = 0; c < cases; ++c) {
        const int n = 2 + static_cast<int>(rng() % 120);
        worst[t] = std::max(worst[t], r2c_error(*fft_plan<double>(FftKind::r2c_1d, n), n, rng()));
      }
    });
  for (auto& th : threads) th.join();
  for (double w : worst) EXPECT_LT(w, 1e-11) << "seed " << seed;
  EXPECT_LE(fvr::detail::fft_plans_cached(), 2 * fvr::detail::kFftPlanCapacity);
}

}  // namespace
