// The oblique real-volume cases of docs/accuracy.md, shared by build/oblique_table and the
// real-volume test: every shared volume, two oblique views of 220 x 220 pixels at the
// smallest voxel spacing, against the independent reference (reference_projection.h) with
// the longest period that fits in memory (32 or 16 times the volume's largest side).
#pragma once

#include <array>
#include <vector>

#include "fvr/memory.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "reference_projection.h"

namespace fvr::cases {

struct SharedVolume {
  const char* name;
  const char* path;  // inside the shared data folder
};

inline constexpr SharedVolume kSharedVolumes[] = {
    {"headsq (CT)", "headsq/headsq.nhdr"},        {"tooth (CT)", "tooth/tooth.nhdr"},
    {"ironProt (simulation)", "ironProt.vtk"},    {"headmr (MRI)", "headmr/HeadMRVolume.mhd"},
    {"mr-dicom-series (MRI)", "mr-dicom-series"}, {"seg3D_MR (MRI)", "seg3D_MR.nii.gz"},
    {"stroke_T1 (MRI)", "stroke_T1.nii.gz"},      {"ch2 (MRI)", "ch2.nii.gz"}};

inline std::vector<View> oblique_views(const Volume& v) {
  const VolumeGeometry& g = v.geometry();
  std::vector<View> views;
  for (auto [az, el, roll] : {std::array<double, 3>{30, 20, 0}, {-65, -35, 10}}) {
    ViewRequest r;
    r.azimuth = az;
    r.elevation = el;
    r.roll = roll;
    r.width = r.height = 220;
    views.push_back(resolve_view(r, g));
  }
  return views;
}

// The reference's period factor: 32 where its buffers take at most a quarter of the memory
// available, else 16.
inline double reference_factor(const Volume& v, const View& view) {
  return reference::reference_bytes(v, view, 32) < 0.25 * static_cast<double>(available_memory())
             ? 32
             : 16;
}

// The error allowed at a tolerance (docs/conventions.md: 1e-5 may reach 2e-5).
inline double allowed_error(double tolerance) {
  return tolerance == 0 ? 1e-3 : (tolerance <= 1e-5 ? 2e-5 : tolerance);
}

}  // namespace fvr::cases
