// Slabs of a spectrum grid, as the ranks of a distributed spectrum hold them (src/mpi): planes
// z_first .. z_first + owned - 1 of the whole grid and the width - 1 planes after them. Each
// slice sample is gathered by the one slab holding its first z tap, the others give zero, so
// the slabs' half slices must sum to the whole grid's, for any partition of the planes (empty
// slabs, slabs thinner than the kernel, one slab for all). Not bit for bit: where the whole
// grid's z taps wrap past M_z a slab's are stored in a row, and the gather sums them in another
// order; a sample counted twice or missed would be off by its own size.
// Property test over random grids, kernels, precisions, views and lighting, without MPI (so
// that the sanitizer build runs it): FVR_SLAB_SEED, FVR_SLAB_CASES.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <type_traits>
#include <vector>

#include "core/resample/spectrum_grid.h"
#include "core/resample/taps.h"
#include "core/view/view_slice.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

namespace fvr {
namespace {

using test_support::env_or;
using test_support::random_noise_volume;
using test_support::random_view;
using test_support::Rng;
using test_support::with_random_precision;

// A slab of `whole`: its planes first .. first + owned - 1 and the ghost planes after them.
template <typename T>
std::unique_ptr<detail::SpectrumGrid<T>> slab_of(const detail::SpectrumGrid<T>& whole, long first,
                                                 long owned, long width) {
  auto g = std::make_unique<detail::SpectrumGrid<T>>();
  g->n = whole.n;
  g->padded = whole.padded;
  g->centre = whole.centre;
  g->ghost = whole.ghost;
  g->tail = whole.tail;
  g->row = whole.row;
  g->z_first = first;
  g->owned = owned;
  g->z_stored = owned > 0 ? owned + width - 1 : 0;
  const long Mz = whole.padded[2], plane = whole.padded[1] * whole.row;
  g->data = detail::HugeArray<std::complex<T>>(std::max<long>(1, g->z_stored * plane));
  for (long s = 0; s < g->z_stored; ++s)
    std::memcpy(static_cast<void*>(g->data.data() + s * plane),
                whole.at(-whole.ghost, 0, (first + s) % Mz), plane * sizeof(std::complex<T>));
  return g;
}

template <typename T>
void check_case(Rng& r, const Volume& v, const SpectrumOptions& o, long c) {
  SpectrumOptions one = o;
  one.threads = 1;
  const detail::TransformPlan plan(v.geometry(), one);
  const Kernel& kernel = plan.kernel;
  const auto whole = detail::build_spectrum_grid<T, float>(plan, v.data.data(), one);
  const long Mz = whole->padded[2], W = kernel.width();
  double terms = 0;  // the bound of a sample's terms
  for (std::size_t i = 0; i < whole->data.size(); ++i)
    terms = std::max(terms, double(std::abs(whole->data[i])));
  terms *= std::pow(detail::kernel_l1(kernel), 3);
  // A random partition of the M_z planes into 1 to 6 slabs, some of them empty
  const long ranks = r.integer(1, 6);
  std::vector<long> cuts{0, Mz};
  for (long k = 1; k < ranks; ++k) cuts.push_back(r.integer(0, Mz));
  std::sort(cuts.begin(), cuts.end());
  std::vector<std::unique_ptr<detail::SpectrumGrid<T>>> slabs;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
    slabs.push_back(slab_of(*whole, cuts[k], cuts[k + 1] - cuts[k], W));
  for (int k = 0; k < 3; ++k) {
    const View view = random_view(r, v.geometry(), 36);
    ProjectOptions po;
    if (r.chance(0.3)) po.lighting.depth_cue = r.uniform(0, 1);
    if (r.chance(0.3)) {
      po.lighting.light = r.direction();
      po.lighting.ambient = r.uniform(0, 1);
    }
    const detail::SliceGrid s = detail::fourier_view_slice(plan, *whole, view, po, 0);
    const std::size_t count = static_cast<std::size_t>(s.L2) * (s.L1 / 2 + 1);
    std::vector<std::complex<T>> expected(count), sum(count), part(count);
    detail::resample_view_slice(plan, *whole, s, expected.data());
    for (const auto& g : slabs) {
      detail::resample_view_slice(plan, *g, s, part.data());
      for (std::size_t i = 0; i < count; ++i) sum[i] += part[i];
    }
    double peak = 0, worst = 0;
    for (std::size_t i = 0; i < count; ++i) {
      peak = std::max(peak, double(std::abs(expected[i])));
      worst = std::max(worst, double(std::abs(sum[i] - expected[i])));
    }
    // Rounding of sums taken in another order: bounds set at widths up to 8, grown beyond with
    // the w^3 terms of each sum (measured up to 2.2 times the width-8 bound at width 14), of the
    // sums' scale: the slice's peak, or where the sums cancel far below their terms, the
    // terms' bound, the grid's largest |G| times the kernel's L1 norm cubed (seed 19074, case
    // 82: width 16, a slice peak of 0.05)
    const double allowed =
        (std::is_same_v<T, float> ? 2e-6 : 1e-14) * std::max(1.0, std::pow(W / 8.0, 3));
    EXPECT_LE(worst, allowed * std::max(peak, terms))
        << "case " << c << " view " << k << ": " << v.size[0] << "x" << v.size[1] << "x"
        << v.size[2] << ", M_z " << Mz << ", width " << W << ", " << slabs.size() << " slabs, "
        << count << " samples";
  }
}

TEST(Slabs, HalfSlicesOfTheSlabsSumToTheWholeGridsExactly) {
  const long seed = env_or("FVR_SLAB_SEED", 1), cases = env_or("FVR_SLAB_CASES", 12);
  for (long c = 0; c < cases; ++c) {
    Rng r(static_cast<unsigned long>(seed * 104729 + c));
    const Volume v = random_noise_volume(r, {r.integer(5, 22), r.integer(5, 22), r.integer(3, 24)});
    SpectrumOptions o;
    o.threads = 1;
    if (r.chance(0.6)) o.kernel_width = static_cast<int>(r.integer(2, 16));  // 9, 11-16: run time
    with_random_precision(r, o, [&](auto t) { check_case<decltype(t)>(r, v, o, c); });
  }
}

}  // namespace
}  // namespace fvr
