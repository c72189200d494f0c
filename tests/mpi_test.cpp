// The distributed spectrum against the single-process one, run under mpiexec with 1 to 4 ranks
// (tests/CMakeLists.txt): every rank builds the same random volume, the distributed spectrum
// from its own slab of it and, on rank 0, the whole spectrum; the images must agree to 1e-6 of
// their peak. Property test over random grids (odd, even, anisotropic, rotated or reflected),
// kernels, precisions, views and lighting: FVR_MPI_SEED, FVR_MPI_CASES.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "fvr/error.h"
#include "fvr/mpi/distributed.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"
#include "random_geometry.h"

namespace fvr {
namespace {

using test_support::env_or;
using test_support::random_frame;
using test_support::random_view;
using test_support::Rng;
using test_support::whole_view;

int rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int ranks() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

// White noise (energy at every frequency, the Nyquist faces included) on a random grid.
Volume random_volume(Rng& r) {
  const std::array<std::int64_t, 3> n{r.integer(5, 24), r.integer(5, 24), r.integer(3, 26)};
  Volume v(n, {r.uniform(0.5, 2), r.uniform(0.5, 2), r.uniform(0.5, 2)},
           {r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5)}, random_frame(r));
  for (float& x : v.data) x = static_cast<float>(r.uniform(-1, 1));
  return v;
}

VolumeSlab slab_of(const Volume& v, const SlabPlanes& p) {
  VolumeSlab s;
  s.geometry = v.geometry();
  s.z_first = p.z_first;
  s.z_count = p.z_count;
  const std::size_t plane = static_cast<std::size_t>(v.size[0] * v.size[1]);
  s.data.assign(v.data.begin() + static_cast<std::ptrdiff_t>(plane * p.z_first),
                v.data.begin() + static_cast<std::ptrdiff_t>(plane * (p.z_first + p.z_count)));
  return s;
}

// The distributed spectrum of v from this rank's slab of it; on rank 0 also the whole one.
DistributedSpectrum distributed(const Volume& v, const SpectrumOptions& o) {
  return DistributedSpectrum(MPI_COMM_WORLD,
                             slab_of(v, DistributedSpectrum::planes(MPI_COMM_WORLD, v.size, o)), o);
}
// The single-process spectrum a distributed one must equal, of the same options.
std::optional<Spectrum> whole_on_root(const Volume& v, const SpectrumOptions& o) {
  std::optional<Spectrum> whole;
  if (rank() == 0) whole.emplace(v, o);
  return whole;
}

double relative_difference(const Image& a, const Image& b) {
  double peak = 0, diff = 0;
  for (std::size_t i = 0; i < b.pixels.size(); ++i) {
    peak = std::max(peak, std::abs(double(b.pixels[i])));
    diff = std::max(diff, std::abs(double(a.pixels[i]) - b.pixels[i]));
  }
  return peak > 0 ? diff / peak : diff;
}

TEST(Distributed, RandomGeometryEqualsOneProcess) {
  const long seed = env_or("FVR_MPI_SEED", 1), cases = env_or("FVR_MPI_CASES", 8);
  double worst = 0;
  for (long c = 0; c < cases; ++c) {
    Rng r(static_cast<unsigned long>(seed * 7919 + c));
    const Volume v = random_volume(r);
    SpectrumOptions o;
    o.threads = 1;
    o.precision = r.chance(0.5) ? Precision::single : Precision::double_;
    if (r.chance(0.5)) o.kernel_width = static_cast<int>(r.integer(2, 8));
    if (r.chance(0.3)) o.tolerance = r.chance(0.5) ? 1e-4 : 1e-2;
    if (r.chance(0.3)) o.quadrature = Quadrature::lattice;
    const DistributedSpectrum dist = distributed(v, o);
    const std::optional<Spectrum> whole = whole_on_root(v, o);
    std::vector<View> views;
    for (int k = 0; k < 3; ++k) {
      const View view = random_view(r, v.geometry(), 40);
      views.push_back(view);
      ProjectOptions po;
      if (r.chance(0.3)) po.lighting.depth_cue = r.uniform(0, 1);
      if (r.chance(0.3)) {
        po.lighting.light = r.direction();
        po.lighting.ambient = r.uniform(0, 1);
      }
      ProjectStats st;
      const Image a = dist.project(view, po, &st);
      if (rank() != 0) {
        EXPECT_EQ(a.width, 0);
        continue;
      }
      ProjectStats one;
      const Image b = whole->project(view, po, &one);
      ASSERT_EQ(a.width, b.width);
      ASSERT_EQ(a.height, b.height);
      const double d = relative_difference(a, b);
      worst = std::max(worst, d);
      EXPECT_LE(d, 1e-6) << "case " << c << " view " << k << ": " << v.size[0] << "x" << v.size[1]
                         << "x" << v.size[2] << ", " << to_string(dist.settings().precision)
                         << ", width " << dist.settings().width << ", " << ranks() << " ranks";
      EXPECT_EQ(st.period, one.period) << "case " << c << " view " << k;
      EXPECT_EQ(st.nodes, one.nodes) << "case " << c << " view " << k;
      EXPECT_EQ(st.tolerance_met, one.tolerance_met) << "case " << c << " view " << k;
    }
    // The same views as a batch, unlit (reductions pipelined every other case)
    std::vector<Image> batch, expected;
    if (rank() == 0)
      for (const View& view : views) expected.push_back(whole->project(view));
    const bool pipelined = c % 2 == 1;
    dist.project(
        views,
        [&](std::size_t i, Image&& img, const ProjectStats&) {
          EXPECT_EQ(i, batch.size());
          batch.push_back(std::move(img));
        },
        {}, pipelined);
    if (rank() != 0) {
      EXPECT_TRUE(batch.empty());
      continue;
    }
    ASSERT_EQ(batch.size(), expected.size());
    for (std::size_t k = 0; k < batch.size(); ++k) {
      const double d = relative_difference(batch[k], expected[k]);
      worst = std::max(worst, d);
      EXPECT_LE(d, 1e-6) << "case " << c << " batch view " << k << (pipelined ? ", pipelined" : "");
    }
  }
  if (rank() == 0)
    std::printf("[ distributed ] %d ranks, %ld cases: worst relative difference %.2e\n", ranks(),
                cases, worst);
}

// Band-limited blobs, both quadratures, single views and batches: within the default tolerance
// of the closed-form projections.
TEST(Distributed, BandLimitedBlobsAgainstTheClosedForm) {
  const long seed = env_or("FVR_MPI_SEED", 1), cases = env_or("FVR_MPI_CASES", 8) / 2;
  for (long c = 0; c < cases; ++c) {
    Rng r(static_cast<unsigned long>(seed * 104729 + c));
    VolumeGeometry g;
    g.size = {r.integer(40, 48), r.integer(40, 48), r.integer(40, 48)};
    g.spacing = {r.uniform(0.9, 1.1), r.uniform(0.9, 1.1), r.uniform(0.9, 1.1)};
    g.direction = random_frame(r);
    const std::vector<GaussianBlob> blobs = random_blobs(g, 3, static_cast<unsigned>(c), true);
    const Volume v = sample_blobs(blobs, g);
    SpectrumOptions o;
    o.threads = 1;
    o.precision = r.chance(0.5) ? Precision::single : Precision::double_;
    if (c % 2 == 1) o.quadrature = Quadrature::lattice;
    const DistributedSpectrum dist = distributed(v, o);
    std::vector<View> views;
    for (int k = 0; k < 3; ++k) views.push_back(whole_view(r, g, 1));
    for (std::size_t k = 0; k < views.size(); ++k) {
      const Image a = dist.project(views[k]);
      if (rank() != 0) continue;
      EXPECT_LE(relative_difference(a, blob_projection(blobs, views[k])), 1e-3)
          << "case " << c << " view " << k;
    }
    dist.project(
        views,
        [&](std::size_t i, Image&& img, const ProjectStats&) {
          EXPECT_LE(relative_difference(img, blob_projection(blobs, views[i])), 1e-3)
              << "case " << c << " batch " << i;
        },
        {}, c % 2 == 0);
  }
}

TEST(Distributed, EveryRankGetsTheSameError) {
  // A Hartley transform is refused on every rank, with the message of rank 0
  Volume v({6, 7, 8}, {1, 1, 1});
  SpectrumOptions o;
  o.threads = 1;
  o.transform = Transform::hartley;
  const VolumeSlab s = slab_of(v, {0, 0});
  try {
    DistributedSpectrum d(MPI_COMM_WORLD, s, o);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("hartley"), std::string::npos) << e.what();
  }
  // A slab of the wrong planes (each rank claims none), and a memory limit no slab fits
  o.transform = Transform::fourier;
  EXPECT_THROW(DistributedSpectrum(MPI_COMM_WORLD, slab_of(v, {0, 0}), o), Error);
  o.memory_limit = 1024;
  try {
    DistributedSpectrum d(MPI_COMM_WORLD,
                          slab_of(v, DistributedSpectrum::planes(MPI_COMM_WORLD, v.size, o)), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("slab"), std::string::npos) << e.what();
  }
  // NaN voxels anywhere are counted over all ranks
  o.memory_limit = 0;
  v.at(1, 2, 7) = NAN;
  try {
    DistributedSpectrum d(MPI_COMM_WORLD,
                          slab_of(v, DistributedSpectrum::planes(MPI_COMM_WORLD, v.size, o)), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1 NaN"), std::string::npos) << e.what();
  }
}

TEST(Distributed, ASinkErrorEndsTheBatchOnEveryRank) {
  // Rank 0's sink fails on the second view (a full disk): every rank throws its message, with
  // the next view's reduction under way (pipelined) or not
  Volume v({11, 9, 14}, {1, 0.8, 1.2});
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = static_cast<float>(i % 7);
  SpectrumOptions o;
  o.threads = 1;
  const DistributedSpectrum d(
      MPI_COMM_WORLD, slab_of(v, DistributedSpectrum::planes(MPI_COMM_WORLD, v.size, o)), o);
  std::vector<View> views;
  for (double az : {0, 40, 80, 120}) {
    ViewRequest q;
    q.azimuth = az;
    views.push_back(resolve_view(q, v.geometry()));
  }
  for (bool pipelined : {false, true}) {
    int written = 0;
    try {
      d.project(
          views,
          [&](std::size_t i, Image&&, const ProjectStats&) {
            if (i == 1) throw Error("disk full");
            ++written;
          },
          {}, pipelined);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
    }
    EXPECT_EQ(written, rank() == 0 ? 1 : 0);
  }
  // and the spectrum renders on afterwards
  const Image img = d.project(views[2]);
  EXPECT_EQ(img.width, rank() == 0 ? views[2].width : 0);
}

TEST(Distributed, EnergyThresholdingIsRefused) {
  Volume v({9, 8, 7}, {1, 1, 1});
  SpectrumOptions o;
  o.threads = 1;
  const DistributedSpectrum d(
      MPI_COMM_WORLD, slab_of(v, DistributedSpectrum::planes(MPI_COMM_WORLD, v.size, o)), o);
  ProjectOptions po;
  po.energy_threshold = 0.01;
  View view = resolve_view({}, v.geometry());
  EXPECT_THROW(d.project(view, po), UsageError);
}

}  // namespace
}  // namespace fvr

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  // Only rank 0 prints; every rank runs and checks
  if (fvr::rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  int any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return any;
}
