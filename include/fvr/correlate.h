// Feature search by cross-correlation (paper section 7): a template is correlated with the
// volume in the Fourier domain, map = IFFT(F . conj(Q)) on zero-padded grids, and the best
// matches are the local maxima of the map.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fvr/geometry.h"
#include "fvr/volume.h"

namespace fvr {

// The correlation map's voxels in double precision, in the volume's voxel order (i fastest).
//
// Raw: map(v) = sum over template voxels t of volume(v + t - c) * pattern(t), with
// c = floor(template size / 2) per axis and the volume zero outside its box (not circular).
// Normalized: the Pearson correlation, in [-1, 1], between the template and the volume window
// under it, both restricted to the part of the footprint inside the volume; windows of
// (near-)zero variance score 0. Only the pattern's voxel values are used, not its geometry.
//
// Throws fvr::UsageError for an empty pattern or one larger than the volume along an axis,
// fvr::Error for an unusable volume, NaN or infinite voxels, a constant pattern with
// `normalized`, or FFT grids larger than `memory_limit` (0: the memory available now),
// checked before allocating. `threads` 0: all hardware threads.
std::vector<double> correlation_values(const Volume& volume, const Volume& pattern, bool normalized,
                                       int threads = 0, std::size_t memory_limit = 0);

// The same map as a float32 volume with the volume's size, spacing, origin and direction.
Volume cross_correlate(const Volume& volume, const Volume& pattern, bool normalized,
                       int threads = 0, std::size_t memory_limit = 0);

struct Peak {
  std::array<std::int64_t, 3> index{0, 0, 0};
  Vec3 world;  // map.world(index): origin + D diag(spacing) index
  double score = 0;
};

// The `top` best local maxima of the map scoring above `threshold`, best first, by greedy
// non-maximum suppression: each accepted peak suppresses every other candidate within
// `separation` voxels along each axis (|di| <= separation[0] and so on). Throws
// fvr::UsageError for top < 1, a negative separation or a NaN threshold.
std::vector<Peak> find_peaks(const Volume& map, int top, double threshold,
                             std::array<std::int64_t, 3> separation);

}  // namespace fvr
