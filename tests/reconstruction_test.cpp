// Reconstruction from projections against the true volume: band-limited Gaussian blobs whose
// projections are computed in closed form (not by the projector), reconstructed by direct
// Fourier inversion, least squares (CGLS) and non-negative least squares, on a tilt series and
// on random views over random anisotropic grids (cryo-EM style). Seeded: FVR_RECON_SEED,
// FVR_RECON_CASES.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/tomography/preconditioner.h"
#include "fvr/ctf.h"
#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/reconstruction.h"
#include "random_geometry.h"

using namespace fvr;
using namespace fvr::test_support;

namespace {

double relative_l2(const Volume& a, const Volume& truth) {
  double e = 0, n = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    e += std::pow(double(a.data[i]) - truth.data[i], 2);
    n += std::pow(double(truth.data[i]), 2);
  }
  return std::sqrt(e / n);
}

// A tilt series about z over 180 degrees, images wide enough for the whole projection.
std::vector<View> tilt_series(const VolumeGeometry& g, int count) {
  ViewRequest q;
  q.width = static_cast<int>(std::ceil(
                std::hypot(g.size[0] * g.spacing.x, g.size[1] * g.spacing.y) / g.min_spacing())) +
            2;
  const View base = resolve_view(q, g);
  std::vector<View> views;
  for (int i = 0; i < count; ++i) views.push_back(orbit(base, 180.0 * i / count));
  return views;
}

std::vector<Image> exact_images(const std::vector<GaussianBlob>& blobs,
                                const std::vector<View>& views) {
  std::vector<Image> images;
  for (const View& v : views) images.push_back(blob_projection(blobs, v));
  return images;
}

// A random grid about 34 units a side (room for band-limited blobs), anisotropic, odd and
// even sizes, off the origin, rotated or reflected.
VolumeGeometry random_blob_grid(Rng& r) {
  VolumeGeometry g;
  g.spacing = {r.uniform(0.8, 1.25), r.uniform(0.8, 1.25), r.uniform(0.8, 1.25)};
  for (int a = 0; a < 3; ++a)
    g.size[a] = static_cast<long>(std::ceil(34 / g.spacing[a])) + r.integer(0, 2);
  g.origin = {r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5)};
  g.direction = random_frame(r);
  return g;
}

// A CTF of defocus 0.08 to 0.25 µm (the grids' units as Å), astigmatic, Cs 0.5 mm: several
// zeros across the band of a grid about 36 units a side.
Ctf random_ctf(Rng& r) {
  Ctf c;
  c.enabled = true;
  c.defocus_u = r.uniform(800, 2500);
  c.defocus_v = c.defocus_u * r.uniform(0.9, 1.1);
  c.defocus_angle = r.uniform(-90, 90);
  c.spherical_aberration = 0.5;
  c.amplitude_contrast = 0.1;
  return c;
}

}  // namespace

TEST(Reconstruction, TiltSeriesOfBlobsAllMethods) {
  VolumeGeometry g;
  g.size = {32, 32, 32};
  const auto blobs = random_blobs(g, 6, 11, true);
  const Volume truth = sample_blobs(blobs, g);
  const auto views = tilt_series(g, 90);
  const auto images = exact_images(blobs, views);

  ReconstructionOptions fourier;
  fourier.method = ReconstructionMethod::fourier;
  ReconstructionReport fourier_report;
  const double e_fourier =
      relative_l2(reconstruct(g, views, images, fourier, &fourier_report), truth);
  EXPECT_EQ(fourier_report.tilt_axis, 2);  // plane by plane
  // The same through the 3-D spectrum
  ReconstructionOptions volume = fourier;
  volume.gridding = FourierGridding::volume;
  ReconstructionReport volume_report;
  const double e_volume = relative_l2(reconstruct(g, views, images, volume, &volume_report), truth);
  EXPECT_EQ(volume_report.tilt_axis, -1);

  ReconstructionOptions cg;
  cg.iterations = 5;
  ReconstructionReport report;
  const double e_cg = relative_l2(reconstruct(g, views, images, cg, &report), truth);
  ASSERT_EQ(report.iterations, 5);
  for (std::size_t i = 1; i < report.residuals.size(); ++i)
    EXPECT_LE(report.residuals[i], report.residuals[i - 1]);  // CGLS: |A x - y| never grows

  ReconstructionOptions nonneg = cg;
  nonneg.nonnegative = true;
  ReconstructionReport nn_report;
  const Volume nn = reconstruct(g, views, images, nonneg, &nn_report);
  const double e_nonneg = relative_l2(nn, truth);
  for (float v : nn.data) ASSERT_GE(v, 0.f);
  EXPECT_LT(nn_report.residuals.back(), nn_report.residuals.front());

  std::printf(
      "blobs 32^3 from 90 views: relative L2 fourier %.2e (3-D gridding %.2e), cg(5) %.2e, "
      "nonneg(5) %.2e\n",
      e_fourier, e_volume, e_cg, e_nonneg);
  EXPECT_LT(e_fourier, 3e-3);
  EXPECT_LT(e_volume, 1e-2);
  EXPECT_LT(e_cg, 6e-4);
  EXPECT_LT(e_nonneg, 3e-3);
  EXPECT_LT(e_cg, e_fourier);
}

// Random grids (odd, anisotropic, rotated), random blobs, views in random directions with
// random up vectors (a cryo-EM data set): least squares recovers the volume.
TEST(Reconstruction, RandomViewsOverRandomGrids) {
  const unsigned seed = static_cast<unsigned>(env_or("FVR_RECON_SEED", 5));
  const long cases = env_or("FVR_RECON_CASES", 1);
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<> u(0, 1);
  std::normal_distribution<> nd;
  for (long c = 0; c < cases; ++c) {
    VolumeGeometry g;
    g.spacing = {0.8 + 0.45 * u(gen), 0.8 + 0.45 * u(gen), 0.8 + 0.45 * u(gen)};
    for (int a = 0; a < 3; ++a)  // about 36 units a side (room for the blobs), odd and even
      g.size[a] = static_cast<long>(std::ceil(36 / g.spacing[a])) + static_cast<long>(u(gen) * 3);
    g.origin = {u(gen) * 10 - 5, u(gen) * 10 - 5, u(gen) * 10 - 5};
    const auto blobs = random_blobs(g, 4, seed + static_cast<unsigned>(c), true);
    const Volume truth = sample_blobs(blobs, g);
    double diag = 0;
    for (int a = 0; a < 3; ++a) diag += std::pow(g.size[a] * g.spacing[a], 2);
    std::vector<View> views;
    for (int i = 0; i < 100; ++i) {
      ViewRequest q;
      q.direction = normalized(Vec3{nd(gen), nd(gen), nd(gen)});
      Vec3 up{nd(gen), nd(gen), nd(gen)};
      while (norm(cross(up, q.direction)) < 0.2 * norm(up)) up = Vec3{nd(gen), nd(gen), nd(gen)};
      q.up = up;
      q.width = q.height = static_cast<int>(std::ceil(std::sqrt(diag) / g.min_spacing())) + 2;
      views.push_back(resolve_view(q, g));
    }
    const auto images = exact_images(blobs, views);
    ReconstructionOptions cg;
    cg.iterations = 6;
    const double e = relative_l2(reconstruct(g, views, images, cg), truth);
    ReconstructionOptions fourier;
    fourier.method = ReconstructionMethod::fourier;
    const double ef = relative_l2(reconstruct(g, views, images, fourier), truth);
    std::printf("case %ld: %ldx%ldx%ld, 100 random views: fourier %.2e, cg(6) %.2e\n", c, g.size[0],
                g.size[1], g.size[2], ef, e);
    EXPECT_LT(e, 6e-3) << "case " << c;
    EXPECT_LT(ef, 5e-2) << "case " << c;
  }
}

// The preconditioner is a symmetric positive definite filter (what conjugate gradients need to
// keep their solution) on random grids, odd, even and one voxel thick along an axis, rotated or
// reflected, from random views: <P a, b> = <a, P b>, <a, P a> > 0, P applied in place equal to
// P applied out of place; its symbol even at the half spectrum's self-conjugate planes.
TEST(Reconstruction, PreconditionerIsSymmetricPositiveDefinite) {
  const unsigned seed = static_cast<unsigned>(env_or("FVR_RECON_SEED", 5));
  const long cases = 4 * env_or("FVR_RECON_CASES", 1);
  Rng r(seed + 3000);
  for (long c = 0; c < cases; ++c) {
    VolumeGeometry g;
    for (int a = 0; a < 3; ++a) {
      g.size[a] = r.chance(0.15) ? 1 : r.integer(2, 13);
      g.spacing[a] = r.uniform(0.5, 2);
    }
    g.direction = random_frame(r);
    std::vector<View> views;
    for (long i = r.integer(1, 12); i > 0; --i) {
      ViewRequest q = random_orientation(r);
      if (r.chance(0.3)) q.direction = g.direction.column(static_cast<int>(r.integer(0, 2)));
      if (std::abs(dot(q.up, q.direction)) > 0.9)
        q.up = cross(q.direction, random_orientation(r).direction);
      views.push_back(resolve_view(q, g));
    }
    detail::Preconditioner P(g, views, 0);
    const std::size_t n = static_cast<std::size_t>(g.voxel_count());
    std::vector<double> a(n), b(n), pa(n), pb(n);
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = r.uniform(-1, 1);
      b[i] = r.uniform(-1, 1);
    }
    P.apply(a, pa);
    P.apply(b, pb);
    double pab = 0, apb = 0, apa = 0, scale = 0;
    for (std::size_t i = 0; i < n; ++i) {
      pab += pa[i] * b[i];
      apb += a[i] * pb[i];
      apa += a[i] * pa[i];
      scale += std::abs(pa[i] * b[i]);
    }
    EXPECT_NEAR(pab, apb, 1e-6 * scale) << "case " << c;
    EXPECT_GT(apa, 0) << "case " << c;
    std::vector<double> in_place = a;
    P.apply(in_place, in_place);
    EXPECT_EQ(in_place, pa) << "case " << c;
    // Self-conjugate planes: (0, y, z) ~ (0, -y, -z) and, n_x even, (n_x/2, y, z) ~ (n_x/2, -y, -z)
    const long nx = g.size[0], ny = g.size[1], nz = g.size[2];
    for (long x : {0L, nx / 2})
      for (long z = 0; z < nz; ++z)
        for (long y = 0; y < ny; ++y) {
          if (x == nx / 2 && nx % 2 != 0 && x != 0) continue;
          EXPECT_FLOAT_EQ(P.symbol(x, y, z), P.symbol(x, (ny - y) % ny, (nz - z) % nz))
              << "case " << c << " at " << x << ", " << y << ", " << z;
        }
  }
}

// Where the views leave a gap (a tilt series over 100 degrees about a rotated grid's axis: the
// missing wedge) on a slab-shaped, anisotropic grid, the filter must put its weight where the
// planes are not: 6 preconditioned iterations fit the data more closely than 6 plain ones (a
// case the random views' near-radial density does not tell from a misplaced filter).
TEST(Reconstruction, PreconditioningFollowsAMissingWedgeOnASlab) {
  VolumeGeometry g;
  g.size = {64, 60, 28};
  g.spacing = {0.9, 1, 1};
  Rng r(17);
  g.direction = random_frame(r);
  const auto blobs = random_blobs(g, 3, 23, true);
  const Vec3 axis = g.direction.column(1), e = g.direction.column(2), f = cross(axis, e);
  std::vector<View> views;
  for (int i = 0; i < 50; ++i) {
    const double t = (-50 + 100.0 * i / 49) * std::numbers::pi / 180;
    ViewRequest q;
    q.direction = std::cos(t) * e + std::sin(t) * f;
    q.up = axis;
    q.width = 84;
    q.height = 70;
    views.push_back(resolve_view(q, g));
  }
  const auto images = exact_images(blobs, views);
  ReconstructionOptions pre, plain;
  pre.iterations = plain.iterations = 6;
  pre.gridding = plain.gridding = FourierGridding::volume;
  plain.precondition = false;
  ReconstructionReport rp, rq;
  reconstruct(g, views, images, pre, &rp);
  reconstruct(g, views, images, plain, &rq);
  std::printf(
      "missing wedge on a %ldx%ldx%ld slab: residual after 6 iterations %.3e "
      "preconditioned, %.3e plain\n",
      g.size[0], g.size[1], g.size[2], rp.residuals.back(), rq.residuals.back());
  // 0.87 of plain CGLS's residual; the ridges turned to the wrong axes give 1.9 times it
  EXPECT_LT(rp.residuals.back(), 0.95 * rq.residuals.back());
}

// The plane-density preconditioner changes how fast conjugate gradients go, not where: on
// random grids (rotated or reflected, anisotropic) from random views, it reaches the volume in
// 6 iterations at least twice as closely as plain CGLS, its residuals never growing; with a
// Tikhonov weight (a unique solution) both arrive at the same volume.
TEST(Reconstruction, PreconditioningConvergesFasterToTheSameSolution) {
  const unsigned seed = static_cast<unsigned>(env_or("FVR_RECON_SEED", 5));
  const long cases = env_or("FVR_RECON_CASES", 1);
  Rng r(seed + 2000);
  for (long c = 0; c < cases; ++c) {
    const VolumeGeometry g = random_blob_grid(r);
    const auto blobs = random_blobs(g, 3, seed + 11 * static_cast<unsigned>(c), true);
    const Volume truth = sample_blobs(blobs, g);
    std::vector<View> views;
    const int count = static_cast<int>(r.integer(60, 100));
    for (int i = 0; i < count; ++i) views.push_back(whole_view(r, g, g.min_spacing()));
    const auto images = exact_images(blobs, views);
    ReconstructionOptions pre, plain;
    pre.iterations = plain.iterations = 6;
    plain.precondition = false;
    ReconstructionReport rp, rq;
    const double ep = relative_l2(reconstruct(g, views, images, pre, &rp), truth);
    const double eq = relative_l2(reconstruct(g, views, images, plain, &rq), truth);
    EXPECT_TRUE(rp.preconditioned) << "case " << c;
    EXPECT_FALSE(rq.preconditioned) << "case " << c;
    for (std::size_t i = 1; i < rp.residuals.size(); ++i)
      EXPECT_LE(rp.residuals[i], rp.residuals[i - 1] * (1 + 1e-9))
          << "case " << c << ", iteration " << i;
    EXPECT_LT(ep, 0.5 * eq) << "case " << c;
    // With lambda the minimiser is unique: both get there
    pre.tikhonov = plain.tikhonov = r.uniform(1, 10);
    pre.iterations = 25;
    plain.iterations = 60;
    const Volume xp = reconstruct(g, views, images, pre), xq = reconstruct(g, views, images, plain);
    const double apart = relative_l2(xp, xq), off = relative_l2(xq, truth);
    std::printf(
        "case %ld: %ldx%ldx%ld, %d views: cg(6) %.2e preconditioned, %.2e plain; lambda %.2f: "
        "%.2e apart (%.2e from the truth)\n",
        c, g.size[0], g.size[1], g.size[2], count, ep, eq, pre.tikhonov, apart, off);
    EXPECT_LT(apart, 1e-4) << "case " << c;
  }
}

// Tilt series about a random axis of random grids (rotated or reflected, anisotropic, odd and
// even sizes): random arcs, view counts, up vectors along the axis or against it, image
// centres off the volume's in the plane and by whole voxels along the axis, images taller
// than the volume. They go plane by plane, and as close to the truth as the 3-D gridding.
TEST(Reconstruction, RandomTiltSeriesGoPlaneByPlane) {
  const unsigned seed = static_cast<unsigned>(env_or("FVR_RECON_SEED", 5));
  const long cases = 2 * env_or("FVR_RECON_CASES", 1);
  Rng r(seed + 1000);
  for (long c = 0; c < cases; ++c) {
    const VolumeGeometry g = random_blob_grid(r);
    const int j = static_cast<int>(r.integer(0, 2));
    const Vec3 axis = g.direction.column(j), e = g.direction.column((j + 1) % 3),
               f = cross(axis, e);
    const auto blobs = random_blobs(g, 4, seed + 7 * static_cast<unsigned>(c), true);
    const Volume truth = sample_blobs(blobs, g);
    const double ps = g.spacing[j];
    double diag = 0;
    for (int a = 0; a < 3; ++a)
      if (a != j) diag += std::pow(g.size[a] * g.spacing[a], 2);
    const long extra = r.integer(0, 3), shift = r.integer(-extra, extra);
    const Vec3 centre = g.center() + r.uniform(-2, 2) * e + r.uniform(-2, 2) * f +
                        static_cast<double>(shift) * ps * axis;
    const int count = static_cast<int>(r.integer(60, 120));
    const double start = r.uniform(0, 360);
    std::vector<View> views;
    for (int i = 0; i < count; ++i) {
      const double t = (start + 180.0 * i / count) * std::numbers::pi / 180;
      ViewRequest q;
      q.direction = std::cos(t) * e + std::sin(t) * f;
      q.up = r.chance(0.5) ? axis : -axis;
      q.center = centre;
      q.pixel_spacing = ps;
      q.width = static_cast<int>(std::ceil((std::sqrt(diag) + 6) / ps)) + 2;
      q.height = static_cast<int>(g.size[j] + 2 * extra);
      views.push_back(resolve_view(q, g));
    }
    const auto images = exact_images(blobs, views);
    ReconstructionOptions fourier;
    fourier.method = ReconstructionMethod::fourier;
    fourier.spectrum.precision = r.chance(0.5) ? Precision::single : Precision::double_;
    ReconstructionReport planes, spectrum;
    const double ep = relative_l2(reconstruct(g, views, images, fourier, &planes), truth);
    fourier.gridding = FourierGridding::volume;
    const double ev = relative_l2(reconstruct(g, views, images, fourier, &spectrum), truth);
    std::printf("case %ld: %ldx%ldx%ld about axis %d, %d views (%s): fourier %.2e, 3-D %.2e\n", c,
                g.size[0], g.size[1], g.size[2], j, count,
                to_string(*fourier.spectrum.precision).c_str(), ep, ev);
    EXPECT_EQ(planes.tilt_axis, j) << "case " << c;
    EXPECT_EQ(spectrum.tilt_axis, -1) << "case " << c;
    EXPECT_LT(ep, 5e-3) << "case " << c;
    EXPECT_LT(ep, 1.2 * ev) << "case " << c;
  }
}

// The planes are independent: images whose rows on even planes are zero (images shorter than
// the volume along the axis, of different widths) reconstruct to zero there, to rounding, with
// kernels of odd and even width (an even width puts the k = 0 sample between taps: its mirror
// must still be exact, or half of each plane's pair leaks into the other); planes no image
// reaches are exactly zero.
TEST(Reconstruction, TiltSeriesPlanesAreIndependent) {
  VolumeGeometry g;
  g.size = {20, 18, 16};
  Rng r(11);
  ViewRequest q;
  q.height = 12;  // planes 2 .. 13
  std::vector<View> views;
  for (int i = 0; i < 30; ++i) {
    q.width = static_cast<int>(r.integer(28, 34));
    views.push_back(orbit(resolve_view(q, g), 180.0 * i / 30));
  }
  std::vector<Image> images;
  for (const View& v : views) {
    Image img(v.width, v.height, v.pixel_spacing);
    for (int b = 0; b < v.height; ++b)  // row b is plane 13 - b
      for (int a = 0; a < v.width; ++a)
        img.pixels[static_cast<std::size_t>(b) * v.width + a] =
            (13 - b) % 2 ? static_cast<float>(r.uniform(0, 1)) : 0.f;
    images.push_back(img);
  }
  for (int width : {3, 4}) {
    ReconstructionOptions fourier;
    fourier.method = ReconstructionMethod::fourier;
    fourier.spectrum.kernel = KernelType::kaiser_bessel;
    fourier.spectrum.kernel_width = width;
    ReconstructionReport report;
    const Volume v = reconstruct(g, views, images, fourier, &report);
    ASSERT_EQ(report.tilt_axis, 2);
    double odd = 0, even = 0, outside = 0;
    for (long z = 0; z < 16; ++z)
      for (long y = 0; y < 18; ++y)
        for (long x = 0; x < 20; ++x) {
          const double a = std::abs(v.at(x, y, z));
          if (z < 2 || z > 13)
            outside = std::max(outside, a);
          else
            (z % 2 ? odd : even) = std::max(z % 2 ? odd : even, a);
        }
    std::printf("kernel width %d: odd planes up to %.3g, even planes %.3g, unreached %.3g\n", width,
                odd, even, outside);
    EXPECT_GT(odd, 0.01);
    EXPECT_LE(even, 1e-6 * odd) << "width " << width;
    EXPECT_EQ(outside, 0.0) << "width " << width;
  }
}

// Views that do not separate (a view off the plane, a pixel spacing other than the voxels', rows
// between the voxel planes) go through the 3-D spectrum.
TEST(Reconstruction, TiltSeriesThatDoNotSeparateGoThroughTheSpectrum) {
  VolumeGeometry g;
  g.size = {30, 29, 28};
  const auto blobs = random_blobs(g, 3, 4, true);
  const Volume truth = sample_blobs(blobs, g);
  const auto check = [&](std::vector<View> views, int axis, const char* what) {
    ReconstructionOptions fourier;
    fourier.method = ReconstructionMethod::fourier;
    ReconstructionReport report;
    const double e =
        relative_l2(reconstruct(g, views, exact_images(blobs, views), fourier, &report), truth);
    EXPECT_EQ(report.tilt_axis, axis) << what;
    EXPECT_LT(e, 5e-2) << what;
  };
  const auto series = [&](double tilt, double ps, double row_offset) {
    ViewRequest q;
    q.width = 44;
    q.height = 28;
    q.pixel_spacing = ps;
    q.center = g.center() + Vec3{0, 0, row_offset};
    const View base = resolve_view(q, g);
    std::vector<View> views;
    for (int i = 0; i < 40; ++i) views.push_back(orbit(base, 180.0 * i / 40));
    views[7].direction = normalized(views[7].direction + Vec3{0, 0, tilt});
    views[7].up =
        normalized(views[7].up - dot(views[7].up, views[7].direction) * views[7].direction);
    views[7].right = cross(views[7].direction, views[7].up);
    return views;
  };
  check(series(0, 1, 0), 2, "the plain series");
  check(series(1e-3, 1, 0), -1, "one view 1e-3 off the plane");
  check(series(1e-7, 1, 0), 2, "one view 1e-7 off (direction cosines to 7 digits)");
  check(series(0, 1.01, 0), -1, "pixels 1 % larger than the voxels");
  check(series(0, 1, 0.5), -1, "rows half a voxel off the planes");
}

TEST(Reconstruction, BadInputIsRefused) {
  VolumeGeometry g;
  g.size = {8, 8, 8};
  const View v = resolve_view(ViewRequest{}, g);
  std::vector<View> views{v, v};
  std::vector<Image> one{Image(v.width, v.height, 1)};
  EXPECT_THROW(reconstruct(g, views, one), UsageError);
  std::vector<Image> wrong{Image(v.width + 1, v.height, 1), Image(v.width, v.height, 1)};
  EXPECT_THROW(reconstruct(g, views, wrong), UsageError);
  std::vector<Image> nan{Image(v.width, v.height, 1), Image(v.width, v.height, 1)};
  nan[1].pixels[0] = NAN;
  EXPECT_THROW(reconstruct(g, views, nan), Error);
  std::vector<Image> ok{Image(v.width, v.height, 1), Image(v.width, v.height, 1)};
  ReconstructionOptions bad;
  bad.iterations = 0;
  EXPECT_THROW(reconstruct(g, views, ok, bad), UsageError);
  bad.iterations = 3;
  bad.tikhonov = -1;
  EXPECT_THROW(reconstruct(g, views, ok, bad), UsageError);
  EXPECT_THROW(reconstruct(g, {}, {}), UsageError);
  VolumeGeometry huge;
  huge.size = {30000, 30000, 30000};
  EXPECT_THROW(reconstruct(huge, views, ok), Error);
  // Both fourier paths check their memory before allocating
  VolumeGeometry big;
  big.size = {96, 96, 96};
  const auto series = tilt_series(big, 8);
  std::vector<Image> blank;
  for (const View& s : series) blank.emplace_back(s.width, s.height, s.pixel_spacing);
  for (auto gridding : {FourierGridding::automatic, FourierGridding::volume}) {
    ReconstructionOptions small;
    small.method = ReconstructionMethod::fourier;
    small.gridding = gridding;
    small.spectrum.memory_limit = std::size_t{1} << 20;
    try {
      reconstruct(big, series, blank, small);
      ADD_FAILURE() << "1 MiB was enough";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("MiB"), std::string::npos) << e.what();
    }
  }
}

namespace {

// CG with the CTFs inside A recovers blobs from images through random CTFs; ignoring them does
// not (the images' contrast is the CTF's, not the volume's).
TEST(Reconstruction, CgWithTheViewsCtfsInsideTheProjection) {
  Rng r(31);
  const VolumeGeometry g = random_blob_grid(r);
  const auto blobs = random_blobs(g, 3, 31, true);
  const Volume truth = sample_blobs(blobs, g);
  std::vector<View> views;
  std::vector<Ctf> ctfs;
  for (int i = 0; i < 60; ++i) {
    views.push_back(whole_view(r, g, g.min_spacing()));
    ctfs.push_back(random_ctf(r));
  }
  SpectrumOptions o;
  o.tolerance = 1e-4;
  const Spectrum sp(truth, o);
  std::vector<Image> images;
  for (std::size_t i = 0; i < views.size(); ++i) {
    ProjectOptions po;
    po.ctf = ctfs[i];
    images.push_back(sp.project(views[i], po));
  }
  ReconstructionOptions with, without;
  with.iterations = without.iterations = 15;
  with.tikhonov = without.tikhonov = 1e-3;
  with.ctfs = ctfs;
  ReconstructionReport rw;
  const double ew = relative_l2(reconstruct(g, views, images, with, &rw), truth);
  const double eo = relative_l2(reconstruct(g, views, images, without), truth);
  std::printf("CTFs inside A: %.3e from the truth; ignored: %.3e\n", ew, eo);
  EXPECT_LT(ew, 0.25 * eo);
  for (std::size_t i = 1; i < rw.residuals.size(); ++i)
    EXPECT_LE(rw.residuals[i], rw.residuals[i - 1] * (1 + 1e-9));
  // Direct Fourier through the same CTFs, the Wiener term from half-sets: clean data barely
  // regularised (their FSC near 1 at low frequency), against the same pass ignoring the CTFs
  ReconstructionOptions fw, fo;
  fw.method = fo.method = ReconstructionMethod::fourier;
  fw.ctfs = ctfs;
  ReconstructionReport rf;
  const double efw = relative_l2(reconstruct(g, views, images, fw, &rf), truth);
  const double efo = relative_l2(reconstruct(g, views, images, fo), truth);
  std::printf("fourier through the CTFs: %.3e from the truth; ignoring them: %.3e\n", efw, efo);
  EXPECT_LT(efw, 0.25 * efo);
  ASSERT_GT(rf.fsc.size(), 3u);
  EXPECT_GT(rf.fsc[1], 0.99);
  EXPECT_GT(rf.fsc_step, 0);
  // A stated SNR takes the term from it, and reports no FSC
  fw.wiener_snr = 1e6;
  ReconstructionReport rs;
  EXPECT_LT(relative_l2(reconstruct(g, views, images, fw, &rs), truth), 0.25 * efo);
  EXPECT_TRUE(rs.fsc.empty());
  fw.wiener_snr = -1;
  EXPECT_THROW(reconstruct(g, views, images, fw), UsageError);
}

// Many noisy views through CTFs (cryo-EM's case): the Wiener term from half-sets against the
// same pass without one (a stated SNR so large the term vanishes, plain division by the
// gridded c^2) and against a stated SNR far too small. Random grids, views, defoci and
// phase-flipped images; FVR_RECON_SEED, FVR_RECON_CASES.
TEST(Reconstruction, FourierThroughCtfsWienerFromHalfSets) {
  const unsigned long seed = static_cast<unsigned long>(env_or("FVR_RECON_SEED", 35));
  const long cases = std::max(1L, env_or("FVR_RECON_CASES", 10) / 5);
  Rng r(seed);
  for (long c = 0; c < cases; ++c) {
    const VolumeGeometry g = random_blob_grid(r);
    const auto blobs = random_blobs(g, 3, static_cast<unsigned>(seed + c), true);
    const Volume truth = sample_blobs(blobs, g);
    SpectrumOptions o;
    o.tolerance = 1e-3;
    const Spectrum sp(truth, o);
    std::vector<View> views;
    std::vector<Ctf> ctfs;
    std::vector<Image> images;
    const bool flipped = r.chance(0.5);
    double power = 0;
    for (int i = 0; i < 300; ++i) {
      views.push_back(whole_view(r, g, g.min_spacing()));
      Ctf f = random_ctf(r);
      f.phase_flipped = flipped;
      ctfs.push_back(f);
      ProjectOptions po;
      po.ctf = f;
      images.push_back(sp.project(views.back(), po));
      for (float p : images.back().pixels) power += double(p) * p;
    }
    // White noise at SNR 1 over the images' mean power
    std::mt19937_64 gen(seed * 100 + static_cast<unsigned long>(c));
    double pixels = 0;
    for (const Image& im : images) pixels += static_cast<double>(im.pixels.size());
    std::normal_distribution<double> noise(0, std::sqrt(power / pixels));
    for (Image& im : images)
      for (float& p : im.pixels) p += static_cast<float>(noise(gen));
    ReconstructionOptions fit, none, tiny;
    fit.method = none.method = tiny.method = ReconstructionMethod::fourier;
    fit.ctfs = none.ctfs = tiny.ctfs = ctfs;
    none.wiener_snr = 1e12;
    tiny.wiener_snr = 1e-4;
    const double e_fit = relative_l2(reconstruct(g, views, images, fit), truth);
    const double e_none = relative_l2(reconstruct(g, views, images, none), truth);
    const double e_tiny = relative_l2(reconstruct(g, views, images, tiny), truth);
    std::printf("case %ld%s: Wiener from half-sets %.3e, none %.3e, SNR 1e-4 %.3e\n", c,
                flipped ? " (phase-flipped)" : "", e_fit, e_none, e_tiny);
    EXPECT_LT(e_fit, 0.7 * e_none) << "seed " << seed << " case " << c;
    EXPECT_LT(e_fit, 0.7 * e_tiny) << "seed " << seed << " case " << c;
  }
}

}  // namespace
