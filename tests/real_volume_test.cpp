// Real volumes (CT, MRI, simulation, DICOM) from the shared data folder: axis-aligned views
// equal exact voxel sums, every file format renders to the same image, and oblique views, chosen
// and random, hold their tolerance against the independent reference.
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <string>
#include <vector>

#include "blob_cases.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "oblique_cases.h"
#include "random_geometry.h"
#include "reference_projection.h"

namespace fs = std::filesystem;
using namespace fvr;

namespace {

const std::string kData = FVR_SHARED_DATA;

Volume load(const std::string& rel) {
  return io::read_volume(kData + "/" + rel, available_memory());
}

#define REQUIRE_DATA(rel)                                            \
  if (!fs::exists(kData + "/" + (rel)))                              \
  GTEST_SKIP() << "shared data not found: " << kData << "/" << (rel) \
               << " (the real-volume tests need the shared data folder beside the checkout)"

// Worst error of the axis views with square pixels against exact voxel sums (-1: none).
double worst_axis_error(const Volume& v, const Spectrum& sp) {
  double worst = -1;
  for (int axis = 0; axis < 3; ++axis) {
    if (!cases::axis_has_square_pixels(v, axis)) continue;
    const View view = cases::axis_view(v, axis);
    worst =
        std::max(worst, cases::relative_error(sp.project(view), cases::voxel_sums(v, view, axis)));
  }
  return worst;
}

class RealVolume : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(RealVolume, AxisAlignedViewsAreExactVoxelSums) {
  REQUIRE_DATA(GetParam());
  const Volume v = load(GetParam());
  const Spectrum def(v);
  const double e_default = worst_axis_error(v, def);
  if (e_default < 0) GTEST_SKIP() << "no axis of " << GetParam() << " has square pixels";
  EXPECT_LE(e_default, 1e-3) << GetParam();
  SpectrumOptions opt;
  opt.tolerance = 1e-5;
  const Spectrum tight(v, opt);
  EXPECT_LE(worst_axis_error(v, tight), 2e-5) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealVolume,
                         ::testing::Values("headsq/headsq.nhdr", "tooth/tooth.nhdr", "ironProt.vtk",
                                           "headmr/HeadMRVolume.mhd", "seg3D_MR.nii.gz",
                                           "stroke_T1.nii.gz", "ch2.nii.gz"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(RealVolumeFormats, EveryFormatRendersTheSameImage) {
  REQUIRE_DATA("headmr/HeadMRVolume.mhd");
  const Volume original = load("headmr/HeadMRVolume.mhd");
  const fs::path dir = fs::temp_directory_path() / ("fvr_formats_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ViewRequest req;
  req.direction = {0.4, 1, -0.3};
  req.up = {0.1, 0, 1};
  const Spectrum ref_spectrum(original);
  const View view = resolve_view(req, ref_spectrum.geometry());
  const Image ref = ref_spectrum.project(view);
  for (const char* ext : {".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz", ".vtk"}) {
    const std::string path = (dir / (std::string("v") + ext)).string();
    io::write_volume(original, path);
    const Volume back = io::read_volume(path, available_memory());
    const Spectrum sp(back);
    // The same view of the world, resolved against the re-read geometry
    const Image img = sp.project(resolve_view(req, sp.geometry()));
    ASSERT_EQ(img.width, ref.width) << ext;
    ASSERT_EQ(img.height, ref.height) << ext;
    EXPECT_LE(cases::relative_error(img, ref), 1e-5) << ext;
  }
  fs::remove_all(dir);
}

TEST(RealVolumeFormats, DicomSeriesLoadsAndRenders) {
  REQUIRE_DATA("mr-dicom-series");
  const Volume v = load("mr-dicom-series");
  EXPECT_EQ(v.size[0], 640);
  EXPECT_EQ(v.size[1], 640);
  EXPECT_EQ(v.size[2], 44);
  EXPECT_NEAR(v.spacing[2], 2.5, 1e-3);
  // One axial projection (along the slice normal), checked against the voxel sums.
  const Spectrum sp(v);
  const View view = cases::axis_view(v, 2);
  const Image img = sp.project(view), truth = cases::voxel_sums(v, view, 2);
  double peak = 0;
  for (float p : truth.pixels) peak = std::max(peak, double(p));
  EXPECT_GT(peak, 0);
  EXPECT_LE(cases::relative_error(img, truth), 1e-3);
}

// Oblique views of every shared volume hold the tolerance asked against the independent
// band-limited reference (tests/truth/reference_projection.h), at the default, 1e-4 and 1e-5.
class ObliqueRealVolume : public ::testing::TestWithParam<cases::SharedVolume> {};

TEST_P(ObliqueRealVolume, ToleranceHoldsAgainstTheReference) {
  const cases::SharedVolume& c = GetParam();
  REQUIRE_DATA(c.path);
  const Volume vol = load(c.path);
  const auto views = cases::oblique_views(vol);
  std::vector<Image> refs;
  for (const View& v : views)
    refs.push_back(reference::band_limited_projection(vol, v, cases::reference_factor(vol, v)));
  for (double tol : {0.0, 1e-4, 1e-5}) {
    SpectrumOptions opt;
    opt.tolerance = tol;
    const Spectrum sp(vol, opt);
    for (std::size_t i = 0; i < views.size(); ++i) {
      ProjectStats st;
      const Image img = sp.project(views[i], {}, &st);
      const double err = reference::relative_error(img, refs[i]);
      EXPECT_LE(err, cases::allowed_error(tol))
          << c.name << " view " << i << " tolerance " << tol << " period "
          << st.period / vol.spacing.x << " nodes " << st.nodes;
      EXPECT_TRUE(st.tolerance_met);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shared, ObliqueRealVolume, ::testing::ValuesIn(cases::kSharedVolumes),
                         [](const auto& info) {
                           std::string n = info.param.path;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

// Random views of a real volume at the default settings (any direction and roll, sides 32 to 320
// pixels, pixels 0.8 to 1.6 voxels, centred up to 10 voxels off the volume's centre) meet the
// tolerance by their fold estimate and against the independent reference (at 8 times the largest
// side). The first case is the view whose period once grew a single step and stopped with its
// estimate at 2.8e-3 (tooth, azimuth 120, 256 x 256). Knobs: FVR_REAL_SEED, FVR_REAL_CASES.
TEST(RandomRealViews, MeetTheToleranceByTheirEstimateAndAgainstTheReference) {
  REQUIRE_DATA("tooth/tooth.nhdr");
  const Volume vol = load("tooth/tooth.nhdr");
  const VolumeGeometry g = vol.geometry();
  const Spectrum sp(vol);
  const long seed = test_support::env_or("FVR_REAL_SEED", 1);
  const long n = test_support::env_or("FVR_REAL_CASES", 5);
  test_support::Rng r(static_cast<unsigned long>(seed));
  for (long i = 0; i <= n; ++i) {
    ViewRequest q;
    if (i == 0) {
      q.azimuth = 120;
      q.width = q.height = 256;
    } else {
      q = test_support::random_orientation(r);
      q.width = static_cast<int>(r.integer(32, 320));
      q.height = static_cast<int>(r.integer(32, 320));
      q.pixel_spacing = g.min_spacing() * r.uniform(0.8, 1.6);
      // (drawn one statement at a time: the order of an expression's operands is unspecified)
      const double offset = r.uniform(0, 10) * g.min_spacing();
      q.center = g.center() + offset * r.direction();
    }
    const View view = resolve_view(q, g);
    if (reference::reference_bytes(vol, view, 8) > 0.25 * static_cast<double>(available_memory()))
      continue;  // the reference does not fit this machine's memory
    ProjectStats st;
    const Image img = sp.project(view, {}, &st);
    const double err =
        reference::relative_error(img, reference::band_limited_projection(vol, view, 8));
    const std::string where = "seed " + std::to_string(seed) + " case " + std::to_string(i) + ": " +
                              std::to_string(q.width) + " x " + std::to_string(q.height) +
                              ", nodes " + std::to_string(st.nodes);
    EXPECT_TRUE(st.tolerance_met) << where;
    EXPECT_LE(err, 1e-3) << where;
  }
}
