// The adjoint: <A x, y> = <x, A^T y> for the projector and its back-projection, over random
// volumes (odd and anisotropic sizes, rotated frames), random views, image sizes, pixel
// spacings and centres, every kernel, both precisions. Seeded and repeatable:
// FVR_ADJOINT_SEED, FVR_ADJOINT_CASES.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "fvr/backprojection.h"
#include "fvr/error.h"
#include "fvr/projector.h"
#include "random_geometry.h"

using namespace fvr;
using namespace fvr::test_support;

namespace {

View random_case_view(Rng& r, const VolumeGeometry& g) {
  ViewRequest q;
  q.direction = r.direction();
  Vec3 up = r.direction();
  while (norm(cross(up, q.direction)) < 0.1) up = r.direction();
  q.up = up;
  q.width = static_cast<int>(r.integer(1, 40));
  q.height = static_cast<int>(r.integer(1, 40));
  q.pixel_spacing = g.min_spacing() * r.uniform(0.5, 2.5);
  if (r.chance(0.5))
    q.center = g.center() + Vec3{r.uniform(-3, 3), r.uniform(-3, 3), r.uniform(-3, 3)};
  return resolve_view(q, g);
}

struct Case {
  VolumeGeometry grid;
  std::vector<View> views;
  SpectrumOptions options;
  std::vector<Ctf> ctfs;  // none, or one per view (the Gauss rule)
  std::string text;
};

Case random_case(Rng& r) {
  Case c;
  for (int a = 0; a < 3; ++a) c.grid.size[a] = r.integer(3, 24);
  for (int a = 0; a < 3; ++a) c.grid.spacing[a] = r.uniform(0.4, 2.0);
  c.grid.origin = {r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5)};
  c.grid.direction = random_frame(r);
  const long n = r.integer(1, 4);
  for (long i = 0; i < n; ++i) c.views.push_back(random_case_view(r, c.grid));
  const int kernel = static_cast<int>(r.integer(0, 3));
  if (kernel == 1) {
    c.options.kernel = KernelType::trilinear;
  } else if (kernel == 2) {
    c.options.kernel = KernelType::hamming_sinc;
    c.options.kernel_width = static_cast<int>(r.integer(2, 16));
  } else if (kernel == 3) {
    c.options.kernel = KernelType::kaiser_bessel;
    c.options.kernel_width = static_cast<int>(r.integer(2, 16));
  }
  if (r.chance(0.3)) c.options.period = r.uniform(2, 3);
  // CTFs of random defoci (in the grid's units as Å), some views without
  if (quadrature_under_test() == Quadrature::gauss && r.chance(0.4))
    for (std::size_t i = 0; i < c.views.size(); ++i) {
      Ctf f;
      f.enabled = r.chance(0.8);
      f.defocus_u = r.uniform(200, 1500);
      f.defocus_v = f.defocus_u * r.uniform(0.8, 1.2);
      f.defocus_angle = r.uniform(-90, 90);
      // (Cs small: at the grids' finest spacings a microscope's 2.7 mm reaches hundreds of units,
      // and the rule's nodes with it)
      f.spherical_aberration = r.uniform(0, 0.1);
      f.phase_shift = r.uniform(0, 90);
      f.bfactor = r.uniform(0, 20);
      f.phase_flipped = r.chance(0.3);
      c.ctfs.push_back(f);
    }
  std::ostringstream s;
  s << "grid " << c.grid.size[0] << "x" << c.grid.size[1] << "x" << c.grid.size[2] << " spacing "
    << c.grid.spacing[0] << "," << c.grid.spacing[1] << "," << c.grid.spacing[2] << ", "
    << c.views.size() << " views, kernel choice " << kernel << " width " << c.options.kernel_width
    << (c.ctfs.empty() ? "" : ", CTFs");
  c.text = s.str();
  return c;
}

// <A x, y> and <x, A^T y> for random x >= 0 and y >= 0, relative to sum |(A x)_i y_i| (the
// scale of the sum's own rounding: |<A x, y>| itself when A x >= 0, and no smaller than that
// where a view sees only the volume's ringing tails, whose signs cancel in the sum), and for
// signed x and y relative to the larger of |A x| |y| and |x| |A^T y|. The transforms' rounding
// is bounded by norms, |A| |x| |y| for either side (|A| the operator norm), and both
// Cauchy-Schwarz bounds are at most that. Either alone can be far below it: a view of a pixel
// or two, whose A x of a signed x cancels while A^T y does not (|A x| |y| = 0.12 against
// |x| |A^T y| = 43 in case 12 of seed 8349).
// Through CTFs the scales are those of the same projector without them, A0: the CTF multiplies
// the node values after the spectrum's gather and before the image transform, so the rounding
// of both is that of A0's values, while A x itself can be far smaller (the CTF is near
// sin(amplitude contrast) ~ 0.1 at the low frequencies where a positive x has its energy).
template <typename T>
std::pair<double, double> dot_errors(const Case& c, Precision precision, Rng& r) {
  SpectrumOptions opt = c.options;
  opt.precision = precision;
  const Projector A(c.grid, c.views, opt, c.ctfs);
  const Projector A0(c.grid, c.views, opt);
  std::vector<T> x(A.volume_size()), y(A.stack_size());
  double worst[2] = {0, 0};
  for (int signed_values = 0; signed_values < 2; ++signed_values) {
    const double lo = signed_values ? -1 : 0;
    for (auto& v : x) v = static_cast<T>(r.uniform(lo, 1));
    for (auto& v : y) v = static_cast<T>(r.uniform(lo, 1));
    std::vector<T> ax(A.stack_size()), aty(A.volume_size());
    A.forward(x, ax);
    A.adjoint(y, aty);
    // The scales' operator: A0 through CTFs
    std::vector<T> sx = ax, sy = aty;
    if (!c.ctfs.empty()) {
      A0.forward(x, sx);
      A0.adjoint(y, sy);
    }
    long double lhs = 0, rhs = 0, nax = 0, ny = 0, abs_sum = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      lhs += static_cast<long double>(ax[i]) * y[i];
      abs_sum += std::abs(static_cast<long double>(sx[i]) * y[i]);
      nax += static_cast<long double>(sx[i]) * sx[i];
      ny += static_cast<long double>(y[i]) * y[i];
    }
    long double nx = 0, naty = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      rhs += static_cast<long double>(x[i]) * aty[i];
      nx += static_cast<long double>(x[i]) * x[i];
      naty += static_cast<long double>(sy[i]) * sy[i];
    }
    const double scale = signed_values
                             ? std::sqrt(static_cast<double>(std::max(nax * ny, nx * naty)))
                             : static_cast<double>(abs_sum);
    worst[signed_values] = scale > 0 ? static_cast<double>(std::abs(lhs - rhs)) / scale : 0;
  }
  return {worst[0], worst[1]};
}

}  // namespace

TEST(Adjoint, DotProductTestOverRandomGeometry) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_ADJOINT_SEED", 20261216));
  const long cases = env_or("FVR_ADJOINT_CASES", 40);
  Rng r(seed);
  double worst_float = 0, worst_double = 0, worst_float_signed = 0, worst_double_signed = 0,
         worst_float_ctf = 0;
  for (long i = 0; i < cases; ++i) {
    const Case c = random_case(r);
    SCOPED_TRACE("case " + std::to_string(i) + " (seed " + std::to_string(seed) + "): " + c.text);
    // Float: 1e-6 (17 ulps) up to width 7. The premultiplication's range grows with the kernel
    // and amplifies float rounding: over 2550 cases of 17 seeds the worst was 8.5e-7 up to width
    // 7, 2.0e-6 at widths 8 to 10 (1.4e-6 in the first case of seed 20261221, width 8) and
    // 2.5e-5 beyond, so 5e-6 and 1e-4 there: still far below what a wrong tap or window gives
    // (the kernel's weights, 1e-3 and more). Double holds every width to 1e-12.
    const int w = c.options.kernel_width;
    const double float_bound = w <= 7 ? 1e-6 : (w <= 10 ? 5e-6 : 1e-4);
    const auto [ef, efs] = dot_errors<float>(c, Precision::single, r);
    const auto [ed, eds] = dot_errors<double>(c, Precision::double_, r);
    EXPECT_LE(ed, 1e-12);
    EXPECT_LE(eds, 1e-12);
    worst_double = std::max(worst_double, ed);
    worst_double_signed = std::max(worst_double_signed, eds);
    // Through CTFs the rule has more nodes (the CTF's point spread widens what it integrates),
    // and float's rounding grows with them: the worst of 560 cases over 14 seeds was 1.6e-6
    // (case 39 of seed 10, default width), the others within 1e-6
    const double bound = c.ctfs.empty() ? float_bound : std::max(float_bound, 2e-6);
    if (!c.ctfs.empty()) worst_float_ctf = std::max({worst_float_ctf, ef, efs});
    EXPECT_LE(ef, bound);
    EXPECT_LE(efs, bound);
    worst_float = std::max(worst_float, ef);
    worst_float_signed = std::max(worst_float_signed, efs);
  }
  std::printf(
      "dot-product test, %ld cases: float %.2e (signed %.2e), double %.2e (signed %.2e); float "
      "with CTFs %.2e\n",
      cases, worst_float, worst_float_signed, worst_double, worst_double_signed, worst_float_ctf);
}

// The projector's images are the spectrum's (at the same fixed period) and back-projection view
// by view is the projector's adjoint of the whole stack.
TEST(Adjoint, ProjectorMatchesSpectrumAndBackprojection) {
  Rng r(7);
  Volume vol({17, 12, 9}, {1.0, 1.3, 0.8}, {1, -2, 3});
  for (auto& v : vol.data) v = static_cast<float>(r.uniform(0, 1));
  std::vector<View> views;
  for (int i = 0; i < 3; ++i) views.push_back(random_case_view(r, vol));
  SpectrumOptions opt;
  opt.precision = Precision::double_;
  opt.period = 2;
  const Spectrum s(vol, opt);
  const Projector A(vol, views, opt);
  std::vector<float> stack(A.stack_size());
  A.forward(vol.data, stack);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Image img = s.project(views[i]);
    for (std::size_t p = 0; p < img.pixels.size(); ++p)
      ASSERT_NEAR(stack[A.offset(i) + p], img.pixels[p], 1e-6) << "view " << i << " pixel " << p;
  }
  Backprojection bp(vol, opt);
  std::vector<double> y(A.stack_size());
  for (auto& v : y) v = r.uniform(-1, 1);
  for (std::size_t i = 0; i < views.size(); ++i)
    bp.add(views[i], std::span<const double>(y).subspan(
                         A.offset(i), static_cast<std::size_t>(views[i].width) * views[i].height));
  EXPECT_EQ(bp.views_added(), views.size());
  const std::vector<double> a = bp.finish_double();
  std::vector<double> b(A.volume_size());
  A.adjoint(y, b);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-12 * (1 + std::abs(b[i])));
  EXPECT_THROW(bp.finish(), Error);
}

TEST(Adjoint, BadInputIsRefused) {
  VolumeGeometry g;
  g.size = {8, 8, 8};
  Backprojection bp(g);
  View v = resolve_view(ViewRequest{}, g);
  Image wrong(v.width + 1, v.height, v.pixel_spacing);
  EXPECT_THROW(bp.add(v, wrong), UsageError);
  Image nan(v.width, v.height, v.pixel_spacing);
  nan.pixels[3] = NAN;
  EXPECT_THROW(bp.add(v, nan), Error);
  VolumeGeometry empty;
  EXPECT_THROW(Backprojection{empty}, UsageError);
  VolumeGeometry huge;
  huge.size = {40000, 40000, 40000};
  EXPECT_THROW(Backprojection{huge}, Error);
  SpectrumOptions hartley;
  hartley.transform = Transform::hartley;
  EXPECT_THROW(Backprojection(g, hartley), UsageError);
  // Arrays whose length is not the grid's or the views' are refused, not read past
  std::vector<double> short_image(static_cast<std::size_t>(v.width) * v.height - 1);
  EXPECT_THROW(bp.add(v, short_image), UsageError);
  const Projector A(g, {v});
  std::vector<float> volume(A.volume_size()), stack(A.stack_size());
  std::vector<float> small(A.volume_size() - 1), large(A.stack_size() + 1);
  EXPECT_THROW(A.forward(small, stack), UsageError);
  EXPECT_THROW(A.forward(volume, large), UsageError);
  EXPECT_THROW(A.adjoint(large, volume), UsageError);
  EXPECT_THROW(A.adjoint(stack, small), UsageError);
  EXPECT_NO_THROW(A.forward(volume, stack));
}

// Projector's derivative images (the Gauss rule's nodes times 2 pi i k) against central
// differences of the image in its view's centre moved along each image axis, and the
// derivative map's own adjoint by the dot-product test, in double over random grids and
// views. FVR_ADJOINT_SEED, FVR_ADJOINT_CASES.
TEST(Adjoint, DerivativeImagesAreTheImagesSlopes) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_ADJOINT_SEED", 20261224));
  const long cases = std::max(1L, env_or("FVR_ADJOINT_CASES", 40) / 8);
  Rng r(seed);
  for (long c = 0; c < cases; ++c) {
    VolumeGeometry g;
    g.spacing = {r.uniform(0.8, 1.2), r.uniform(0.8, 1.2), r.uniform(0.8, 1.2)};
    for (int a = 0; a < 3; ++a) g.size[a] = r.integer(10, 16);
    g.origin = {r.uniform(-3, 3), r.uniform(-3, 3), r.uniform(-3, 3)};
    g.direction = random_frame(r);
    const View v = whole_view(r, g, g.min_spacing() * r.uniform(0.5, 1));
    std::vector<double> x(static_cast<std::size_t>(g.voxel_count()));
    for (auto& e : x) e = r.uniform(0, 1);
    SpectrumOptions o;
    o.precision = Precision::double_;
    o.tolerance = 1e-6;
    // (the two moved images share their nodes, the centre entering only their phases: the
    // difference quotient is the rule's own slope, to h^2)
    const double h = 1e-3 * v.pixel_spacing;
    for (int axis = 1; axis <= 2; ++axis) {
      SCOPED_TRACE("case " + std::to_string(c) + " (seed " + std::to_string(seed) + "), axis " +
                   std::to_string(axis));
      // Moving the centre by +h along the axis moves the image's content by -h
      const Vec3 e = axis == 1 ? v.right : -v.up;
      View ahead = v, behind = v;
      ahead.center = v.center + h * e;
      behind.center = v.center - h * e;
      const Projector D(g, {v}, o, {}, axis), A(g, {ahead, behind}, o);
      std::vector<double> d(D.stack_size()), pair(A.stack_size());
      D.forward(x, d);
      A.forward(x, pair);
      const std::size_t n = d.size();
      double worst = 0, peak = 0;
      for (std::size_t i = 0; i < n; ++i) {
        worst = std::max(worst, std::abs(d[i] - (pair[i] - pair[n + i]) / (2 * h)));
        peak = std::max(peak, std::abs(d[i]));
      }
      EXPECT_LT(worst, 1e-4 * peak);
      // <D x, y> = <x, D^T y>
      std::vector<double> y(n), dty(x.size());
      for (auto& e2 : y) e2 = r.uniform(-1, 1);
      D.adjoint(y, dty);
      long double lhs = 0, rhs = 0, nd = 0, ny = 0;
      for (std::size_t i = 0; i < n; ++i) {
        lhs += static_cast<long double>(d[i]) * y[i];
        nd += static_cast<long double>(d[i]) * d[i];
        ny += static_cast<long double>(y[i]) * y[i];
      }
      for (std::size_t i = 0; i < x.size(); ++i) rhs += static_cast<long double>(x[i]) * dty[i];
      EXPECT_LE(std::abs(static_cast<double>(lhs - rhs)),
                1e-12 * std::sqrt(static_cast<double>(nd * ny)));
    }
  }
  // Refused: a derivative out of range, and under the lattice
  const VolumeGeometry g{{8, 8, 8}, {1, 1, 1}, {0, 0, 0}, Mat3{}};
  EXPECT_THROW(Projector(g, {}, {}, {}, 3), UsageError);
  SpectrumOptions lattice;
  lattice.quadrature = Quadrature::lattice;
  EXPECT_THROW(Projector(g, {}, lattice, {}, 1), UsageError);
}
