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
  if (options.ctf.enabled)
    throw UsageError("the CTF acts on the Gauss rule's nodes; not with --quadrature lattice");
  if (options.derivative != 0)
    throw UsageError("an image's derivative is the Gauss rule's; not with --quadrature lattice");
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
// The slice's memory is checked against `memory_limit` (the request's own when it sets one).
template <typename T>
SliceGrid fourier_view_slice(const TransformPlan& plan, const SpectrumGrid<T>& grid,
                             const View& view, const ProjectOptions& options,
                             std::size_t memory_limit);
template <typename T>
void resample_view_slice(const TransformPlan& plan, const SpectrumGrid<T>& grid, const SliceGrid& s,
                         std::complex<T>* slice);
template <typename T>
Image finish_view(const View& view, const SliceGrid& s, std::complex<T>* slice, T* plane,
                  int threads, ProjectStats* stats);

// One view on the lattice of the plan's fixed period, with every option of ProjectOptions
// (slice.cpp, hartley.cpp).
template <typename T>
Image project_view(const TransformPlan& plan, const SpectrumGrid<T>& grid, const View& view,
                   const ProjectOptions& options, ProjectStats* stats);
template <typename T>
Image project_view(const TransformPlan& plan, const HartleyGrid<T>& grid, const View& view,
                   const ProjectOptions& options, ProjectStats* stats);

// The same view without options or statistics, the crop written to `pixels` (W x H, row 0 at
// the top) in the pixels' own type: the lattice's linear map for Projector (slice.cpp).
template <typename T, typename Out>
void project_linear(const TransformPlan& plan, const SpectrumGrid<T>& grid, const View& view,
                    Out* pixels);

// The volume's continuous Fourier transform at world frequency eta, as the grid interpolates it.
template <typename T>
std::complex<double> transform_at(const TransformPlan& plan, const SpectrumGrid<T>& grid, Vec3 eta);
template <typename T>
std::complex<double> transform_at(const TransformPlan& plan, const HartleyGrid<T>& grid, Vec3 eta);

// The Fourier half spectrum's values at n index frequencies kappa (any sign) from a Hartley
// grid's, as the Fourier grid would interpolate them (the Gauss rule's nodes, hartley.cpp).
template <typename T>
void hartley_nodes(const HartleyGrid<T>& grid, const Kernel& kernel, const Vec3* kappa,
                   std::size_t n, int threads, std::complex<T>* out);

}  // namespace fvr::detail
