// The front end the Fourier (slice.cpp) and Hartley (hartley.cpp) lattice paths share: a request
// checked and its slice costed before anything is allocated, the slice grid built. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>

#include "fvr/image.h"
#include "fvr/projection.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"
#include "view/slice_geometry.h"
#include "view/slice_lighting.h"
#include "view/slice_options.h"

namespace fvr::detail {

// The slice of one view: its geometry, the weights of its options and its lighting (set by the
// Fourier path, which knows the grid's size).
struct SliceGrid : SliceGeometry, SliceWeights {
  SliceLighting light;
};

// Checks the request, then what its slice costs (`slice_bytes(L)`: the path's buffers for a
// period L) against the memory limit, and only then builds the slice grid.
template <typename SliceBytes>
SliceGrid view_slice(const VolumeGeometry& geom, const std::array<long, 3>& centre,
                     const View& view, const ProjectOptions& options, double period_factor,
                     std::size_t memory_limit, SliceBytes slice_bytes) {
  check_request(view, options);
  const std::size_t limit = options.memory_limit ? options.memory_limit : memory_limit;
  const std::array<int, 2> L = slice_period(slice_period_needed(geom, view, period_factor));
  require_slice_memory(slice_bytes(L) + slice_table_bytes(L, view), limit,
                       "the slice of this " + std::to_string(view.width) + "x" +
                           std::to_string(view.height) + " view (" + std::to_string(L[0]) + "x" +
                           std::to_string(L[1]) + " samples)");
  SliceGrid s;
  static_cast<SliceGeometry&>(s) = make_slice_geometry(geom, centre, view, L);
  static_cast<SliceWeights&>(s) = slice_weights(s, options, view.pixel_spacing);
  return s;
}

// The stages of a Fourier view (slice.cpp), for a caller that resamples a slice in parts (the
// slabs of a distributed grid, each its own samples, the others zero) and finishes it once:
// the request checked and the slice grid made; the half slice, L2 rows of L1/2 + 1 samples,
// resampled; its inverse transform into `plane` (L2 x L1) and the crop, with the statistics
// (the period) when asked for.
template <typename T>
SliceGrid fourier_view_slice(const SpectrumGrid<T>& grid, const Kernel& kernel,
                             const VolumeGeometry& geom, const View& view,
                             const ProjectOptions& options, double period_factor,
                             std::size_t memory_limit);
template <typename T>
void resample_view_slice(const SpectrumGrid<T>& grid, const Kernel& kernel, const SliceGrid& s,
                         int threads, std::complex<T>* slice);
template <typename T>
Image finish_view(const View& view, const SliceGrid& s, std::complex<T>* slice, T* plane,
                  int threads, ProjectStats* stats);

}  // namespace fvr::detail
