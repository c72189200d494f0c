// Phantoms: built-in test volumes, and Gaussian blobs whose projections have a closed form.
#pragma once

#include <string>
#include <vector>

#include "fvr/image.h"
#include "fvr/lighting.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

// A Gaussian A exp(-1/2 (x - mean)^T covariance^-1 (x - mean)), world units.
struct GaussianBlob {
  double amplitude = 1;
  Vec3 mean;
  Mat3 covariance;
};

// Samples the blob sum on the voxel centres of a grid.
Volume sample_blobs(const std::vector<GaussianBlob>& blobs, const VolumeGeometry& grid);

// Closed-form line integral of the blob sum along the line p + t d (d unit), t over R.
double blob_line_integral(const std::vector<GaussianBlob>& blobs, Vec3 p, Vec3 d);

// The exact projection of the blobs for every pixel of a view.
Image blob_projection(const std::vector<GaussianBlob>& blobs, const View& view);

// The exact lit projection of the blobs (fvr::Lighting on a volume of geometry `grid`, which
// sets D and h): per pixel the closed-form integral of w(t) (A f - (1 - A) h l . grad f) along
// its ray, from the Gaussians' moments along the ray up to the second.
Image blob_lit_projection(const std::vector<GaussianBlob>& blobs, const View& view,
                          const Lighting& lighting, const VolumeGeometry& grid);

// `count` band-limited blobs for a grid (docs/conventions.md: every standard deviation >= 2.2 voxel
// spacings, every centre >= 6 standard deviations inside the box of voxel centres), random but
// reproducible from `seed`; anisotropic ones have distinct axes in a random orientation.
std::vector<GaussianBlob> random_blobs(const VolumeGeometry& grid, int count, unsigned seed,
                                       bool anisotropic);

// The 3-D Shepp-Logan head phantom (Kak and Slaney's ten ellipsoids) on an n^3 grid of unit
// spacing centred on the origin; z is the head's long axis, y anterior-posterior. Each voxel
// holds the ellipsoids' partial volumes about it (tent-weighted over +-1 voxel), close to
// band-limited, so that projections do not ring with the edges' aliasing. `modified`:
// Toft's higher-contrast densities (1, -0.8, -0.2, -0.2, 0.1 ...), whose inner structures show
// in a projection.
Volume shepp_logan(int n, bool modified = false);

// A band-limited blob phantom on an n^3 grid of unit spacing (exact projections known).
Volume blob_phantom(int n);
std::vector<GaussianBlob> blob_phantom_blobs(int n);

// "shepp-logan", "modified-shepp-logan" or "blobs"; throws fvr::UsageError for other names or n
// < 8.
Volume make_phantom(const std::string& name, int n);

}  // namespace fvr
