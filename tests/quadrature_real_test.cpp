// The Gauss quadrature on real volumes (the shared data folder; skipped without it): 16^3 crops
// of each CT, MRI and simulation, cut through the anatomy on every face (energy up to the
// Nyquist faces and sharp borders, where the lattice needed its longest periods), at two oblique
// views and one elevation-0 view, against the exact band-limited projection at each tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "truth/exact_projection.h"

namespace fs = std::filesystem;
using namespace fvr;

namespace {

const std::string kData = FVR_SHARED_DATA;

// The 16^3 block about the voxel at the given fractions of the volume, its world position kept.
Volume crop(const Volume& v, std::array<double, 3> at) {
  std::array<std::int64_t, 3> n, o;
  for (int a = 0; a < 3; ++a) {
    n[a] = std::min<std::int64_t>(16, v.size[a]);
    o[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(at[a] * v.size[a]) - n[a] / 2, 0,
                                    v.size[a] - n[a]);
  }
  const Vec3 origin = v.world({double(o[0]), double(o[1]), double(o[2])});
  Volume c(n, v.spacing, origin, v.direction);
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i)
        c.data[(k * n[1] + j) * n[0] + i] =
            v.data[((k + o[2]) * v.size[1] + (j + o[1])) * v.size[0] + (i + o[0])];
  return c;
}

class QuadratureRealVolume : public ::testing::TestWithParam<const char*> {};

#define REQUIRE_SHARED(path)                          \
  if (!fs::exists(path))                              \
  GTEST_SKIP() << "shared data not found: " << (path) \
               << " (the real-volume tests need the shared data folder beside the checkout)"

TEST_P(QuadratureRealVolume, CropsMeetEveryToleranceAgainstTheExactProjection) {
  const std::string path = kData + "/" + GetParam();
  REQUIRE_SHARED(path);
  const Volume full = io::read_volume(path, available_memory());
  const Volume v = crop(full, {0.5, 0.45, 0.55});
  const auto& levels = truth::kToleranceLevels;
  const Vec3 dirs[] = {{1, 1, -0.3}, {-0.4, 0.7, 0.6}, {1, 2, 0}};
  for (const Vec3& d : dirs) {
    ViewRequest q;
    q.direction = d;
    q.width = 24;
    q.height = 22;
    const View view = resolve_view(q, v.geometry());
    const std::vector<double> truth = truth::exact_projection(v, view);
    double peak = 0;
    for (double t : truth) peak = std::max(peak, std::abs(t));
    ASSERT_GT(peak, 0);
    for (const truth::ToleranceLevel& l : levels) {
      SpectrumOptions o;
      o.quadrature = Quadrature::gauss;
      o.tolerance = l.tolerance;
      o.precision = l.precision;
      const Image img = Spectrum(v, o).project(view);
      double worst = 0;
      for (std::size_t i = 0; i < truth.size(); ++i)
        worst = std::max(worst, std::abs(img.pixels[i] - truth[i]));
      EXPECT_LE(worst / peak, l.bound) << GetParam() << " view " << d.x << "," << d.y << "," << d.z
                                       << " tolerance " << l.tolerance;
      std::printf("%s view %g,%g,%g tolerance %g: %.2e\n", GetParam(), d.x, d.y, d.z, l.tolerance,
                  worst / peak);
    }
  }
}

// The whole volume at an elevation-0 view (where the lattice's reference did not converge to
// 1e-4) against the exact projection at six pixels, at 1e-5 (build/exact_table has every view
// and tolerance: docs/accuracy-exact.md).
TEST_P(QuadratureRealVolume, WholeVolumeMeetsTheToleranceAtSomePixels) {
  const std::string path = kData + "/" + GetParam();
  REQUIRE_SHARED(path);
  const Volume v = io::read_volume(path, available_memory());
  ViewRequest q;
  q.azimuth = 50;
  q.width = q.height = 160;
  const View view = resolve_view(q, v.geometry());
  SpectrumOptions o;
  o.quadrature = Quadrature::gauss;
  o.tolerance = 1e-5;
  const Image img = Spectrum(v, o).project(view);
  double peak = 0;
  for (float p : img.pixels) peak = std::max(peak, std::abs(double(p)));
  ASSERT_GT(peak, 0);
  const truth::ExactProjection exact(v, view);
  const int at[6][2] = {{40, 50}, {80, 80}, {120, 60}, {60, 120}, {100, 110}, {79, 30}};
  for (const auto& [a, b] : at) {
    const double truth = exact.at_parallel(a, b);
    EXPECT_LE(std::abs(img.at(a, b) - truth) / peak, 2e-5)
        << GetParam() << " pixel " << a << "," << b;
  }
}

INSTANTIATE_TEST_SUITE_P(SharedData, QuadratureRealVolume,
                         ::testing::Values("headsq/headsq.nhdr", "tooth/tooth.nhdr", "ironProt.vtk",
                                           "headmr/HeadMRVolume.mhd", "seg3D_MR.nii.gz",
                                           "stroke_T1.nii.gz", "ch2.nii.gz", "mr-dicom-series"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
