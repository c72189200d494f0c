// Feature search by cross-correlation against independent truth: direct sums over the template,
// direct Pearson correlations over the overlap, and templates planted at known positions.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>

#include "fvr/correlate.h"
#include "fvr/error.h"
#include "test_volumes.h"

using namespace fvr;

namespace {

using fvr::testing::feature;

using Index3 = std::array<std::int64_t, 3>;

Volume random_volume(Index3 n, unsigned seed, double lo, double hi, Vec3 spacing = {1, 1, 1},
                     Vec3 origin = {}) {
  Volume v(n, spacing, origin);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  for (float& x : v.data) x = static_cast<float>(u(rng));
  return v;
}

bool inside(const Volume& v, std::int64_t i, std::int64_t j, std::int64_t k) {
  return i >= 0 && j >= 0 && k >= 0 && i < v.size[0] && j < v.size[1] && k < v.size[2];
}

// The (volume voxel, template voxel) pairs of the footprint at v that lie inside the volume.
template <typename F>
void for_overlap(const Volume& f, const Volume& p, Index3 v, F visit) {
  for (std::int64_t tk = 0; tk < p.size[2]; ++tk)
    for (std::int64_t tj = 0; tj < p.size[1]; ++tj)
      for (std::int64_t ti = 0; ti < p.size[0]; ++ti) {
        const std::int64_t i = v[0] + ti - p.size[0] / 2, j = v[1] + tj - p.size[1] / 2,
                           k = v[2] + tk - p.size[2] / 2;
        if (inside(f, i, j, k)) visit(double(f.at(i, j, k)), double(p.at(ti, tj, tk)));
      }
}

double direct_sum(const Volume& f, const Volume& p, Index3 v) {
  double s = 0;
  for_overlap(f, p, v, [&](double a, double b) { s += a * b; });
  return s;
}

// Two-pass Pearson correlation of the overlapping pairs.
double direct_pearson(const Volume& f, const Volume& p, Index3 v) {
  std::vector<double> a, b;
  for_overlap(f, p, v, [&](double x, double y) {
    a.push_back(x);
    b.push_back(y);
  });
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / a.size(), mb += b[i] / b.size();
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// Adds the template to the volume with its voxel c = floor(size / 2) on `centre`, cut at the box.
void plant(Volume& v, const Volume& p, Index3 centre) {
  for (std::int64_t tk = 0; tk < p.size[2]; ++tk)
    for (std::int64_t tj = 0; tj < p.size[1]; ++tj)
      for (std::int64_t ti = 0; ti < p.size[0]; ++ti) {
        const std::int64_t i = centre[0] + ti - p.size[0] / 2, j = centre[1] + tj - p.size[1] / 2,
                           k = centre[2] + tk - p.size[2] / 2;
        if (inside(v, i, j, k)) v.at(i, j, k) += p.at(ti, tj, tk);
      }
}

Volume noise_volume(Index3 n, double sigma, unsigned seed, Vec3 spacing = {1, 1, 1},
                    Vec3 origin = {}) {
  Volume v(n, spacing, origin);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, sigma);
  for (float& x : v.data) x = static_cast<float>(g(rng));
  return v;
}

double contrast(const Volume& p) {
  const auto [lo, hi] = std::minmax_element(p.data.begin(), p.data.end());
  return *hi - *lo;
}

Index3 half_size(const Volume& p) {
  return {std::max<std::int64_t>(1, p.size[0] / 2), std::max<std::int64_t>(1, p.size[1] / 2),
          std::max<std::int64_t>(1, p.size[2] / 2)};
}

}  // namespace

TEST(Correlate, RawMapIsTheDirectSumWithZeroOutsideTheBox) {
  // Volumes of non-zero mean: any circular wrap would add the far side's voxels at the borders.
  const std::vector<std::pair<Index3, Index3>> cases = {
      {{12, 10, 9}, {3, 4, 5}}, {{7, 6, 5}, {7, 6, 5}}, {{9, 8, 11}, {2, 1, 6}}};
  for (const auto& [n, s] : cases) {
    const Volume f = random_volume(n, 11, 0.5, 1.5, {0.7, 1.3, 2.1}, {5, -3, 2});
    const Volume p = random_volume(s, 12, -1, 1);
    const std::vector<double> map = correlation_values(f, p, false, 2);
    ASSERT_EQ(map.size(), f.data.size());
    double err = 0, peak = 0;
    for (std::int64_t k = 0; k < n[2]; ++k)
      for (std::int64_t j = 0; j < n[1]; ++j)
        for (std::int64_t i = 0; i < n[0]; ++i) {
          const double truth = direct_sum(f, p, {i, j, k});
          err = std::max(err, std::abs(map[(k * n[1] + j) * n[0] + i] - truth));
          peak = std::max(peak, std::abs(truth));
        }
    std::printf("[ measured ] raw %lldx%lldx%lld * %lldx%lldx%lld: max error / max |map| %.2e\n",
                (long long)n[0], (long long)n[1], (long long)n[2], (long long)s[0], (long long)s[1],
                (long long)s[2], err / peak);
    EXPECT_LE(err / peak, 1e-9);

    // The float32 map carries the volume's geometry and the same values, rounded
    const Volume m = cross_correlate(f, p, false, 1);
    EXPECT_EQ(m.size, f.size);
    EXPECT_EQ(m.spacing.y, f.spacing.y);
    EXPECT_EQ(m.origin.x, f.origin.x);
    for (std::size_t v = 0; v < map.size(); ++v) ASSERT_NEAR(m.data[v], map[v], 1e-6 * peak) << v;
  }
}

TEST(Correlate, NormalizedMapIsPearsonOverTheOverlap) {
  const Index3 n{14, 11, 9}, s{5, 4, 3};
  const Volume f = random_volume(n, 21, 2, 5, {0.5, 1, 1.5});
  const Volume p = random_volume(s, 22, -3, 7);
  const std::vector<double> map = correlation_values(f, p, true, 2);
  double err = 0;
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i)
        err = std::max(err,
                       std::abs(map[(k * n[1] + j) * n[0] + i] - direct_pearson(f, p, {i, j, k})));
  std::printf("[ measured ] normalized: max |score - direct Pearson| %.2e\n", err);
  EXPECT_LE(err, 1e-9);
}

TEST(Correlate, FlatWindowsScoreZero) {
  // A volume that is constant on its lower half: those windows have no variance.
  Volume f = random_volume({16, 12, 20}, 31, -1, 1);
  for (std::int64_t k = 0; k < 10; ++k)
    for (std::int64_t j = 0; j < 12; ++j)
      for (std::int64_t i = 0; i < 16; ++i) f.at(i, j, k) = 3.f;
  const Volume p = random_volume({5, 5, 5}, 32, 0, 1);
  const Volume map = cross_correlate(f, p, true);
  for (std::int64_t k = 0; k < 20; ++k)
    for (std::int64_t j = 0; j < 12; ++j)
      for (std::int64_t i = 0; i < 16; ++i) {
        const float r = map.at(i, j, k);
        ASSERT_TRUE(std::isfinite(r));
        ASSERT_LE(std::abs(r), 1.f);
        if (k <= 7) {  // the footprint is all flat
          ASSERT_EQ(r, 0.f) << i << " " << j << " " << k;
        }
      }
}

TEST(Correlate, FindsPlantedTemplatesAtFacesAndCorners) {
  const Volume p = feature({7, 9, 6});
  const Index3 n{48, 44, 40};
  Volume f = noise_volume(n, 0.03 * contrast(p), 41, {0.8, 1.1, 1.5}, {-20, 10, 5});
  const std::vector<Index3> planted = {
      {20, 22, 18},  // interior
      {1, 30, 12},   // one voxel from the face i = 0
      {30, 8, 38},   // one voxel from the face k = n - 1
      {46, 1, 1},    // corner region: within two voxels of three faces
  };
  for (const Index3& c : planted) plant(f, p, c);

  const auto t0 = std::chrono::steady_clock::now();
  const Volume map = cross_correlate(f, p, true, 2);
  const std::vector<Peak> peaks = find_peaks(map, 10, 0.5, half_size(p));
  const double ms =
      1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(peaks.size(), planted.size());
  std::set<Index3> found;
  double worst = 1;
  for (const Peak& pk : peaks) {
    found.insert(pk.index);
    EXPECT_GT(pk.score, 0.9) << pk.index[0] << " " << pk.index[1] << " " << pk.index[2];
    worst = std::min(worst, pk.score);
  }
  EXPECT_EQ(found, std::set<Index3>(planted.begin(), planted.end()));
  // The best score away from the plants
  const std::vector<Peak> all = find_peaks(map, 5, -1, half_size(p));
  ASSERT_EQ(all.size(), 5u);
  std::printf("[ measured ] planted: lowest planted score %.4f, best other peak %.4f, %.0f ms\n",
              worst, all[4].score, ms);
  EXPECT_LT(all[4].score, 0.5);
}

TEST(Correlate, NoiseAloneHasNoPeakAboveTheDefaultThreshold) {
  const Volume p = feature({7, 9, 6});
  const Volume f = noise_volume({48, 44, 40}, 0.03 * contrast(p), 51);
  const Volume map = cross_correlate(f, p, true, 2);
  EXPECT_TRUE(find_peaks(map, 5, 0.5, half_size(p)).empty());
  const std::vector<Peak> best = find_peaks(map, 1, -1, half_size(p));
  ASSERT_EQ(best.size(), 1u);
  std::printf("[ measured ] noise only: best score %.4f at %lld %lld %lld\n", best[0].score,
              (long long)best[0].index[0], (long long)best[0].index[1],
              (long long)best[0].index[2]);
}

TEST(Correlate, WorldCoordinatesFollowTheGeometry) {
  // A rotated, anisotropic, offset grid: world = origin + D diag(spacing) index.
  const Vec3 spacing{0.5, 2, 1.25}, origin{10, -5, 3};
  Mat3 d;
  d.m = {{{0, -1, 0}, {0.6, 0, 0.8}, {-0.8, 0, 0.6}}};
  const Volume p = feature({5, 5, 5});
  Volume f = noise_volume({24, 20, 18}, 0.02 * contrast(p), 61, spacing, origin);
  f.direction = d;
  const Index3 at{7, 12, 9};
  plant(f, p, at);
  const Volume map = cross_correlate(f, p, true);
  EXPECT_EQ(map.direction.m, d.m);
  const std::vector<Peak> peaks = find_peaks(map, 1, 0.5, half_size(p));
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_EQ(peaks[0].index, at);
  const double x = 7 * 0.5, y = 12 * 2, z = 9 * 1.25;  // diag(spacing) index
  EXPECT_NEAR(peaks[0].world.x, 10 + 0 * x - 1 * y + 0 * z, 1e-12);
  EXPECT_NEAR(peaks[0].world.y, -5 + 0.6 * x + 0 * y + 0.8 * z, 1e-12);
  EXPECT_NEAR(peaks[0].world.z, 3 - 0.8 * x + 0 * y + 0.6 * z, 1e-12);
}

TEST(Correlate, GreedyNonMaximumSuppression) {
  Volume map({24, 16, 18}, {1, 1, 1});
  map.at(10, 10, 10) = 0.9f;
  map.at(12, 11, 10) = 0.8f;  // within 3 of the best: suppressed
  map.at(14, 10, 10) = 0.7f;  // 4 from the best along i: kept
  map.at(10, 10, 13) = 0.6f;  // exactly 3 from the best along k: suppressed
  map.at(0, 0, 0) = 0.3f;     // on the border, below 0.5
  const Index3 sep{3, 3, 3};
  auto indices = [](const std::vector<Peak>& peaks) {
    std::vector<Index3> out;
    for (const Peak& p : peaks) out.push_back(p.index);
    return out;
  };
  EXPECT_EQ(indices(find_peaks(map, 10, 0.5, sep)),
            (std::vector<Index3>{{10, 10, 10}, {14, 10, 10}}));
  EXPECT_EQ(indices(find_peaks(map, 1, 0.5, sep)), (std::vector<Index3>{{10, 10, 10}}));
  EXPECT_EQ(indices(find_peaks(map, 10, 0.1, sep)),
            (std::vector<Index3>{{10, 10, 10}, {14, 10, 10}, {0, 0, 0}}));
  // A smaller separation keeps the near neighbours
  EXPECT_EQ(find_peaks(map, 10, 0.5, {1, 1, 1}).size(), 4u);
  EXPECT_FLOAT_EQ(find_peaks(map, 1, 0.5, sep)[0].score, 0.9f);
}

TEST(Correlate, RefusesBadInput) {
  const Volume f = random_volume({10, 8, 6}, 71, 0, 1);
  const Volume p = random_volume({3, 3, 3}, 72, 0, 1);
  auto message = [](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };

  // NaN voxels, in the volume or the template
  Volume nan_f = f;
  nan_f.at(2, 3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(cross_correlate(nan_f, p, false), Error);
  EXPECT_NE(message([&] { cross_correlate(nan_f, p, false); }).find("1 NaN"), std::string::npos);
  Volume nan_p = p;
  nan_p.at(0, 0, 0) = std::numeric_limits<float>::infinity();
  EXPECT_NE(message([&] { cross_correlate(f, nan_p, true); }).find("template has 1 NaN"),
            std::string::npos);

  // Empty or larger-than-volume templates are usage errors
  EXPECT_THROW(cross_correlate(f, Volume{}, false), UsageError);
  const Volume big = random_volume({3, 9, 3}, 73, 0, 1);
  EXPECT_THROW(cross_correlate(f, big, false), UsageError);
  EXPECT_NE(message([&] { cross_correlate(f, big, false); }).find("larger than the volume"),
            std::string::npos);

  // A constant template has no normalized score; its raw map is a box sum
  Volume flat(p.size, {1, 1, 1});
  std::fill(flat.data.begin(), flat.data.end(), 2.f);
  EXPECT_NE(message([&] { cross_correlate(f, flat, true); }).find("constant"), std::string::npos);
  EXPECT_NO_THROW(cross_correlate(f, flat, false));

  // Grids that do not fit are refused before allocating
  EXPECT_NE(message([&] { cross_correlate(f, p, false, 1, 4096); }).find("needs"),
            std::string::npos);

  // Peak picking arguments
  const Volume map = cross_correlate(f, p, false);
  EXPECT_THROW(find_peaks(map, 0, 0, {1, 1, 1}), UsageError);
  EXPECT_THROW(find_peaks(map, 1, 0, {1, -1, 1}), UsageError);
  EXPECT_THROW(find_peaks(map, 1, std::nan(""), {1, 1, 1}), UsageError);
  EXPECT_THROW(cross_correlate(f, p, false, -1), UsageError);
}
