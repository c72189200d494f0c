// Feature search by cross-correlation: zero-padded FFT correlation, normalisation by window
// sums, and peak picking with non-maximum suppression.
#include "fvr/correlate.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include "fvr/error.h"
#include "fvr/fftw.h"
#include "fvr/memory.h"
#include "fvr/settings.h"
#include "fvr/threads.h"
#include "util/fft.h"

namespace fvr {

namespace {

using Index3 = std::array<std::int64_t, 3>;

// Windows whose variance is below this fraction of the whole volume's (or template's) score 0.
constexpr double kFlatVariance = 1e-6;

std::string size_text(const Index3& n) {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

std::size_t count(const Index3& n) {
  return static_cast<std::size_t>(n[0] * n[1] * n[2]);
}

void check_inputs(const Volume& volume, const Volume& pattern) {
  validate(volume);
  for (int a = 0; a < 3; ++a)
    if (pattern.size[a] <= 0 || pattern.data.empty())
      throw UsageError("the template is empty (size " + size_text(pattern.size) + ")");
  try {
    validate(pattern);
  } catch (const Error& e) {
    throw Error(std::string("template: ") + e.what());
  }
  static const char* axis_name[3] = {"x (i)", "y (j)", "z (k)"};
  for (int a = 0; a < 3; ++a)
    if (pattern.size[a] > volume.size[a])
      throw UsageError("the template (" + size_text(pattern.size) +
                       ") is larger than the volume (" + size_text(volume.size) + ") along " +
                       axis_name[a] + "; crop the template or pick a larger volume");
  if (const auto bad = count_nonfinite(volume); bad > 0)
    throw Error("the volume has " + std::to_string(bad) +
                " NaN or infinite voxels; replace them before correlating");
  if (const auto bad = count_nonfinite(pattern); bad > 0)
    throw Error("the template has " + std::to_string(bad) +
                " NaN or infinite voxels; replace them before correlating");
}

// Mean and variance of the voxels, in double.
std::pair<double, double> mean_variance(const std::vector<float>& v) {
  double sum = 0;
  for (float x : v) sum += x;
  const double mean = sum / static_cast<double>(v.size());
  double ss = 0;
  for (float x : v) ss += (x - mean) * (x - mean);
  return {mean, ss / static_cast<double>(v.size())};
}

// A real grid of M_x x M_y x M_z doubles padded for an in-place r2c transform: rows of
// 2 (M_x/2 + 1) reals, x fastest.
struct Grid {
  std::array<long, 3> m{};
  long row = 0;  // reals per row
  detail::FftwArray<double> data;

  explicit Grid(std::array<long, 3> size)
      : m(size), row(2 * (size[0] / 2 + 1)), data(elements(size)) {}
  static std::size_t elements(std::array<long, 3> size) {
    return static_cast<std::size_t>(size[2]) * size[1] * 2 * (size[0] / 2 + 1);
  }
  double* line(long y, long z) const { return data.data() + (z * m[1] + y) * row; }
  std::complex<double>* spectrum() const {
    return reinterpret_cast<std::complex<double>*>(data.data());
  }
  std::size_t spectrum_size() const { return data.size() / 2; }
};

// In-place 3-D transform of a grid, forward (r2c) or inverse (c2r, unnormalised).
void transform(Grid& g, bool forward, int threads) {
  auto* c = reinterpret_cast<fftw_complex*>(g.data.data());
  const int nz = static_cast<int>(g.m[2]), ny = static_cast<int>(g.m[1]),
            nx = static_cast<int>(g.m[0]);
  const detail::Plan<double> plan("the 3-D correlation transform", [&] {
    return forward ? fftw_plan_dft_r2c_3d(nz, ny, nx, g.data.data(), c, FFTW_ESTIMATE)
                   : fftw_plan_dft_c2r_3d(nz, ny, nx, c, g.data.data(), FFTW_ESTIMATE);
  });
  plan.execute(threads);
}

// In place along one axis: out(v) = sum of in(v + d), d in [lo, hi], zero outside the volume.
void box_sum(std::vector<double>& v, const Index3& n, int axis, std::int64_t lo, std::int64_t hi,
             int threads) {
  const std::int64_t len = n[axis];
  const std::int64_t stride = axis == 0 ? 1 : (axis == 1 ? n[0] : n[0] * n[1]);
  const std::int64_t lines = n[0] * n[1] * n[2] / len;
  parallel_for(lines, threads, [&](std::int64_t begin, std::int64_t end) {
    std::vector<double> prefix(static_cast<std::size_t>(len + 1));
    for (std::int64_t l = begin; l < end; ++l) {
      // First voxel of line l
      std::int64_t base = 0;
      if (axis == 0) base = l * n[0];
      if (axis == 1) base = (l / n[0]) * n[0] * n[1] + l % n[0];
      if (axis == 2) base = l;
      prefix[0] = 0;
      for (std::int64_t x = 0; x < len; ++x) prefix[x + 1] = prefix[x] + v[base + x * stride];
      for (std::int64_t x = 0; x < len; ++x) {
        const std::int64_t a = std::clamp<std::int64_t>(x + lo, 0, len);
        const std::int64_t b = std::clamp<std::int64_t>(x + hi + 1, 0, len);
        v[base + x * stride] = prefix[b] - prefix[a];
      }
    }
  });
}

// Summed-volume table of a small array: S(a, b, c) = sum over t < (a, b, c).
struct SummedTable {
  Index3 s{};
  std::vector<double> t;
  SummedTable(const Index3& size, const std::vector<double>& values) : s(size) {
    t.assign(static_cast<std::size_t>((s[0] + 1) * (s[1] + 1) * (s[2] + 1)), 0.0);
    for (std::int64_t k = 0; k < s[2]; ++k)
      for (std::int64_t j = 0; j < s[1]; ++j)
        for (std::int64_t i = 0; i < s[0]; ++i)
          at(i + 1, j + 1, k + 1) = values[(k * s[1] + j) * s[0] + i] + at(i, j + 1, k + 1) +
                                    at(i + 1, j, k + 1) + at(i + 1, j + 1, k) - at(i, j, k + 1) -
                                    at(i, j + 1, k) - at(i + 1, j, k) + at(i, j, k);
  }
  double& at(std::int64_t i, std::int64_t j, std::int64_t k) {
    return t[static_cast<std::size_t>((k * (s[1] + 1) + j) * (s[0] + 1) + i)];
  }
  double at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return t[static_cast<std::size_t>((k * (s[1] + 1) + j) * (s[0] + 1) + i)];
  }
  // Sum over the box [lo, hi) per axis.
  double sum(const Index3& lo, const Index3& hi) const {
    return at(hi[0], hi[1], hi[2]) - at(lo[0], hi[1], hi[2]) - at(hi[0], lo[1], hi[2]) -
           at(hi[0], hi[1], lo[2]) + at(lo[0], lo[1], hi[2]) + at(lo[0], hi[1], lo[2]) +
           at(hi[0], lo[1], lo[2]) - at(lo[0], lo[1], lo[2]);
  }
};

// Turns the correlation of the mean-free volume and template into Pearson scores.
void normalize(std::vector<double>& map, const Volume& volume, const Volume& pattern,
               double volume_mean, double volume_variance, double pattern_mean,
               double pattern_variance, int threads) {
  const Index3 n = volume.size, s = pattern.size;
  Index3 c{};
  for (int a = 0; a < 3; ++a) c[a] = s[a] / 2;

  // Window sums of the volume and its square over the footprint, clipped to the volume
  std::vector<double> sf(map.size()), sff(map.size());
  parallel_for(static_cast<std::int64_t>(map.size()), threads,
               [&](std::int64_t begin, std::int64_t end) {
                 for (std::int64_t v = begin; v < end; ++v) {
                   const double f = volume.data[v] - volume_mean;
                   sf[v] = f;
                   sff[v] = f * f;
                 }
               });
  for (int a = 0; a < 3; ++a) {
    box_sum(sf, n, a, -c[a], s[a] - 1 - c[a], threads);
    box_sum(sff, n, a, -c[a], s[a] - 1 - c[a], threads);
  }

  // Template sums over any sub-box of the template
  std::vector<double> p(pattern.data.size()), pp(pattern.data.size());
  for (std::size_t t = 0; t < p.size(); ++t) {
    p[t] = pattern.data[t] - pattern_mean;
    pp[t] = p[t] * p[t];
  }
  const SummedTable sp(s, p), spp(s, pp);

  // Pearson score per voxel over the template's overlap with the volume
  const double flat_f = kFlatVariance * volume_variance;
  const double flat_p = kFlatVariance * pattern_variance;
  parallel_for(n[2], threads, [&](std::int64_t k0, std::int64_t k1) {
    for (std::int64_t k = k0; k < k1; ++k)
      for (std::int64_t j = 0; j < n[1]; ++j)
        for (std::int64_t i = 0; i < n[0]; ++i) {
          const Index3 v{i, j, k};
          Index3 lo{}, hi{};
          double overlap = 1;
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::max<std::int64_t>(0, c[a] - v[a]);
            hi[a] = std::min<std::int64_t>(s[a], n[a] + c[a] - v[a]);
            overlap *= static_cast<double>(hi[a] - lo[a]);
          }
          const std::size_t at = static_cast<std::size_t>((k * n[1] + j) * n[0] + i);
          const double p_sum = sp.sum(lo, hi), f_sum = sf[at];
          const double var_f = sff[at] - f_sum * f_sum / overlap;
          const double var_p = spp.sum(lo, hi) - p_sum * p_sum / overlap;
          if (var_f <= flat_f * overlap || var_p <= flat_p * overlap) {
            map[at] = 0;
            continue;
          }
          const double r = (map[at] - f_sum * p_sum / overlap) / std::sqrt(var_f * var_p);
          map[at] = std::clamp(r, -1.0, 1.0);
        }
  });
}

std::vector<double> correlate(const Volume& volume, const Volume& pattern, bool normalized,
                              int threads, std::size_t memory_limit, double extra_bytes) {
  check_inputs(volume, pattern);
  if (threads < 0) throw UsageError("threads: must be 0 (all) or positive");
  if (threads == 0) threads = hardware_threads();
  const Index3 n = volume.size, s = pattern.size;

  // Means and variances: the normalized score is computed on mean-free data
  double f_mean = 0, f_var = 0, p_mean = 0, p_var = 0;
  if (normalized) {
    std::tie(f_mean, f_var) = mean_variance(volume.data);
    std::tie(p_mean, p_var) = mean_variance(pattern.data);
    if (!(p_var > 0))
      throw Error(
          "the template is constant; the normalized correlation needs a template with "
          "contrast");
  }

  // Grid sizes and memory, checked before allocating
  std::array<long, 3> m{};
  for (int a = 0; a < 3; ++a) {
    const std::int64_t size = fft_size(n[a] + s[a] - 1);
    if (size > INT_MAX) throw Error("the correlation grid is too large for FFTW");
    m[a] = static_cast<long>(size);
  }
  const double voxels = static_cast<double>(count(n));
  const double bytes = 2.0 * static_cast<double>(Grid::elements(m)) * sizeof(double) + 8 * voxels +
                       (normalized ? 16 * voxels : 0) + extra_bytes;
  require_memory(bytes, memory_limit,
                 "correlating a " + size_text(n) + " volume with a " + size_text(s) +
                     " template (FFT grids " + size_text({m[0], m[1], m[2]}) + ")");

  // Pad and transform the volume
  Grid f(m);
  parallel_for(m[2], threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < m[1]; ++y) {
        double* row = f.line(y, z);
        std::fill(row, row + f.row, 0.0);
        if (z >= n[2] || y >= n[1]) continue;
        const float* src = &volume.data[static_cast<std::size_t>((z * n[1] + y) * n[0])];
        for (long x = 0; x < n[0]; ++x) row[x] = src[x] - f_mean;
      }
  });
  transform(f, true, threads);

  // Place the template with voxel c at the origin (wrapped), and transform it
  Grid q(m);
  std::fill(q.data.data(), q.data.data() + q.data.size(), 0.0);
  for (std::int64_t k = 0; k < s[2]; ++k)
    for (std::int64_t j = 0; j < s[1]; ++j) {
      double* row = q.line((j - s[1] / 2 + m[1]) % m[1], (k - s[2] / 2 + m[2]) % m[2]);
      for (std::int64_t i = 0; i < s[0]; ++i)
        row[(i - s[0] / 2 + m[0]) % m[0]] = pattern.at(i, j, k) - p_mean;
    }
  transform(q, true, threads);

  // Multiply by the conjugate template spectrum, scaled for the unnormalised inverse
  const double scale = 1.0 / (static_cast<double>(m[0]) * m[1] * m[2]);
  std::complex<double>* F = f.spectrum();
  const std::complex<double>* Q = q.spectrum();
  parallel_for(static_cast<std::int64_t>(f.spectrum_size()), threads,
               [&](std::int64_t begin, std::int64_t end) {
                 for (std::int64_t e = begin; e < end; ++e) F[e] *= std::conj(Q[e]) * scale;
               });
  q.data.reset();

  // Inverse transform and crop to the volume
  transform(f, false, threads);
  std::vector<double> map(count(n));
  parallel_for(n[2], threads, [&](std::int64_t z0, std::int64_t z1) {
    for (std::int64_t z = z0; z < z1; ++z)
      for (std::int64_t y = 0; y < n[1]; ++y)
        std::copy(f.line(y, z), f.line(y, z) + n[0], &map[(z * n[1] + y) * n[0]]);
  });
  f.data.reset();

  if (normalized) normalize(map, volume, pattern, f_mean, f_var, p_mean, p_var, threads);
  return map;
}

}  // namespace

std::vector<double> correlation_values(const Volume& volume, const Volume& pattern, bool normalized,
                                       int threads, std::size_t memory_limit) {
  return correlate(volume, pattern, normalized, threads, memory_limit, 0);
}

Volume cross_correlate(const Volume& volume, const Volume& pattern, bool normalized, int threads,
                       std::size_t memory_limit) {
  const std::vector<double> values = correlate(volume, pattern, normalized, threads, memory_limit,
                                               4.0 * static_cast<double>(volume.data.size()));
  Volume map;
  map.size = volume.size;
  map.spacing = volume.spacing;
  map.origin = volume.origin;
  map.direction = volume.direction;
  map.data.resize(values.size());
  std::transform(values.begin(), values.end(), map.data.begin(),
                 [](double v) { return static_cast<float>(v); });
  return map;
}

std::vector<Peak> find_peaks(const Volume& map, int top, double threshold, Index3 separation) {
  if (top < 1) throw UsageError("top: must be at least 1, got " + std::to_string(top));
  if (std::isnan(threshold)) throw UsageError("threshold: must be a number");
  for (auto d : separation)
    if (d < 0) throw UsageError("separation: must be 0 or more voxels");
  validate(map);
  const Index3 n = map.size;

  // Candidates: voxels above the threshold that no neighbour exceeds, per plane
  struct Candidate {
    double score;
    std::int64_t at;
  };
  std::vector<std::vector<Candidate>> planes(static_cast<std::size_t>(n[2]));
  parallel_for(n[2], 0, [&](std::int64_t k0, std::int64_t k1) {
    for (std::int64_t k = k0; k < k1; ++k)
      for (std::int64_t j = 0; j < n[1]; ++j)
        for (std::int64_t i = 0; i < n[0]; ++i) {
          const float value = map.at(i, j, k);
          if (!(value > threshold)) continue;
          bool maximum = true;
          for (std::int64_t dk = -1; dk <= 1 && maximum; ++dk)
            for (std::int64_t dj = -1; dj <= 1 && maximum; ++dj)
              for (std::int64_t di = -1; di <= 1 && maximum; ++di) {
                const std::int64_t x = i + di, y = j + dj, z = k + dk;
                if (x < 0 || y < 0 || z < 0 || x >= n[0] || y >= n[1] || z >= n[2]) continue;
                if (map.at(x, y, z) > value) maximum = false;
              }
          if (maximum) planes[k].push_back({value, (k * n[1] + j) * n[0] + i});
        }
  });
  std::vector<Candidate> candidates;
  for (auto& p : planes) candidates.insert(candidates.end(), p.begin(), p.end());
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.score != b.score ? a.score > b.score : a.at < b.at;
  });

  // Greedy suppression, best first
  std::vector<Peak> peaks;
  for (const Candidate& cand : candidates) {
    if (static_cast<int>(peaks.size()) >= top) break;
    const Index3 index{cand.at % n[0], (cand.at / n[0]) % n[1], cand.at / (n[0] * n[1])};
    const bool suppressed = std::any_of(peaks.begin(), peaks.end(), [&](const Peak& p) {
      for (int a = 0; a < 3; ++a)
        if (std::abs(p.index[a] - index[a]) > separation[a]) return false;
      return true;
    });
    if (suppressed) continue;
    const Vec3 idx{static_cast<double>(index[0]), static_cast<double>(index[1]),
                   static_cast<double>(index[2])};
    peaks.push_back({index, map.world(idx), cand.score});
  }
  return peaks;
}

}  // namespace fvr
