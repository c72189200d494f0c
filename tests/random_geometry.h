// Seeded random geometry for the property tests: the environment knobs, a generator with the
// draws the tests share, random orthonormal frames (reflected half of the time), random views,
// random noise volumes and a random choice of precision.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>

#include "fvr/geometry.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::test_support {

inline long env_or(const char* name, long fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : fallback;
}

// The quadrature the suites that hold for both run under: the default's (gauss), or the
// lattice with FVR_TEST_QUADRATURE=lattice (ctest runs them once each way, the second time with
// the prefix "lattice.").
inline Quadrature quadrature_under_test() {
  const char* q = std::getenv("FVR_TEST_QUADRATURE");
  return q && std::string(q) == "lattice" ? Quadrature::lattice : Quadrature::gauss;
}
// For the suites of the lattice's own machinery (its period, its samples, the paths that have no
// other quadrature: Hartley, distributed spectra).
inline SpectrumOptions lattice_options() {
  SpectrumOptions o;
  o.quadrature = Quadrature::lattice;
  return o;
}
inline SpectrumOptions test_spectrum_options() {
  SpectrumOptions o;
  o.quadrature = quadrature_under_test();
  return o;
}

struct Rng {
  std::mt19937_64 gen;
  explicit Rng(unsigned long seed) : gen(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<>(a, b)(gen); }
  long integer(long a, long b) { return std::uniform_int_distribution<long>(a, b)(gen); }
  bool chance(double p) { return uniform(0, 1) < p; }
  // Skewed towards small values: most cases stay cheap, some reach the top of the range.
  long small(long lo, long hi) {
    const double u = uniform(0, 1);
    return lo + static_cast<long>(std::floor((hi - lo + 1) * u * u * u));
  }
  Vec3 direction() {
    std::normal_distribution<> n;
    Vec3 v{n(gen), n(gen), n(gen)};
    return norm(v) > 1e-6 ? normalized(v) : Vec3{0, 1, 0};
  }
};

// A random orthonormal frame, reflected half of the time.
inline Mat3 random_frame(Rng& r) {
  Mat3 m;
  if (r.chance(0.25)) return m;
  const Vec3 a = r.direction();
  Vec3 b = r.direction();
  b = normalized(b - dot(a, b) * a);
  Vec3 c = cross(a, b);
  if (r.chance(0.5)) c = -c;
  for (int i = 0; i < 3; ++i) {
    m.m[i][0] = a[i];
    m.m[i][1] = b[i];
    m.m[i][2] = c[i];
  }
  return m;
}

// A volume of n voxels with random spacing (0.5 to 2 per axis), origin and frame, its voxels
// uniform in [-1, 1].
inline Volume random_noise_volume(Rng& r, const std::array<std::int64_t, 3>& n) {
  // Drawn one statement at a time: the order of a call's arguments is unspecified
  const Vec3 spacing{r.uniform(0.5, 2), r.uniform(0.5, 2), r.uniform(0.5, 2)};
  const Vec3 origin{r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5)};
  const Mat3 frame = random_frame(r);
  Volume v(n, spacing, origin, frame);
  for (float& x : v.data) x = static_cast<float>(r.uniform(-1, 1));
  return v;
}

// Sets o's precision to float or double, each half of the time, and calls check with a value
// of that type (check(float{}) or check(double{})).
template <typename Check>
void with_random_precision(Rng& r, SpectrumOptions& o, Check&& check) {
  if (r.chance(0.5)) {
    o.precision = Precision::single;
    check(float{});
  } else {
    o.precision = Precision::double_;
    check(double{});
  }
}

// A view request with a random direction and a random up orthogonal to it (any roll).
inline ViewRequest random_orientation(Rng& r) {
  ViewRequest q;
  q.direction = r.direction();
  Vec3 up = r.direction();
  while (std::abs(dot(up, q.direction)) > 0.95) up = r.direction();
  q.up = normalized(up - dot(up, q.direction) * q.direction);
  return q;
}

// A random view of a volume: any direction and roll, sides 4 to max_side pixels, pixels 0.6 to
// 1.8 times the finest voxel spacing, centred up to 3 units off the volume's centre.
inline View random_view(Rng& r, const VolumeGeometry& g, int max_side) {
  ViewRequest q = random_orientation(r);
  q.width = static_cast<int>(r.integer(4, max_side));
  q.height = static_cast<int>(r.integer(4, max_side));
  q.pixel_spacing = g.min_spacing() * r.uniform(0.6, 1.8);
  // The offset's direction drawn before its length, in statements of their own (in one
  // expression their order was unspecified; GCC drew the direction first, so the cases stay)
  const Vec3 offset = r.direction();
  q.center = g.center() + r.uniform(0, 3) * offset;
  return resolve_view(q, g);
}

// A random view of a volume whose image holds its whole projection (4 pixels to spare): any
// direction and roll, pixel spacing ps. A band-limited volume's projection held whole may
// render below twice the volume's side (docs/math.md, "The period"); a cropped one may not.
inline View whole_view(Rng& r, const VolumeGeometry& g, double ps) {
  ViewRequest q = random_orientation(r);
  q.pixel_spacing = ps;
  const Vec3 right = cross(q.direction, q.up);
  q.width = static_cast<int>(std::ceil(2 * g.projected_half_extent(right) / ps)) + 4;
  q.height = static_cast<int>(std::ceil(2 * g.projected_half_extent(q.up) / ps)) + 4;
  return resolve_view(q, g);
}

}  // namespace fvr::test_support
