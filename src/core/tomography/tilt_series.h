// Direct Fourier reconstruction of a tilt series, slice by slice. When every view turns about
// one axis of the grid (each view direction perpendicular to it, each image's up along it)
// and the images' rows fall on the grid's planes across that axis (pixel spacing equal to the
// voxel spacing there, row centres on voxel centres), row b of every image is the projection
// of one plane of the volume only: the 3-D problem separates into one 2-D problem per plane,
// the same for every plane but for the data. The 2-D gridding needs no kernel along the axis
// (no interpolation there, no deapodisation), its density weights are computed once for all
// planes, and each plane's grid fits in cache. Internal.
#pragma once

#include <optional>
#include <vector>

#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/transform_plan.h"

namespace fvr::detail {

struct TiltAxis {
  int axis = 2;               // the grid axis every view turns about
  std::vector<double> row0;   // per view: the grid index along the axis of image row 0
  std::vector<int> row_step;  // per view: the index step per row down (+1 or -1)
};

// The axis the views share, if the geometry separates as above: every row within 1e-4 of a
// voxel of its plane along the rays through the volume and across the image, row 0 that near
// a voxel plane, the views' frames orthonormal; nothing otherwise (also for NaN).
std::optional<TiltAxis> find_tilt_axis(const VolumeGeometry& grid, const std::vector<View>& views);

// What the slice-by-slice reconstruction holds at once on `threads` threads (bytes).
double tilt_series_bytes(const VolumeGeometry& grid, const std::vector<View>& views,
                         const TiltAxis& tilt, const Settings& settings, int threads);

// Reconstructs into `out` (the grid's voxels, x fastest): per plane the images' rows
// transformed, gridded with the kernel at density-compensated weights (the planes' density of
// reconstruction.cpp, then `refinements` Pipe-Menon steps), inverse transformed, cropped and
// deapodised. The plan's geometry is the grid's; T: the precision of the transforms and grids.
template <typename T>
void tilt_series_fourier(const TransformPlan& plan, const std::vector<View>& views,
                         const std::vector<Image>& images, const TiltAxis& tilt, double slab_factor,
                         int refinements, float* out);

}  // namespace fvr::detail
