// A view as a quadrature (docs/math.md, "The view as a quadrature"): the slice region's
// Gauss-Legendre rule (slice_rule.h), the spectrum interpolated at its nodes, the image formed
// from them by the non-uniform transform (image_transform.h). Its node counts depend on the
// view's geometry and the tolerance alone, so the projection is one linear map of the voxels,
// exact to the tolerance at any view of any volume. Internal.
#pragma once

#include <cstddef>

#include "fvr/filter.h"
#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "spectrum_grid.h"

namespace fvr::detail {

// The tolerance's shares: the kernel's (the spectrum's settings, docs/accuracy.md), the
// quadrature's and the image transform's.
struct QuadratureBudget {
  double rule = 0, image = 0;
};
QuadratureBudget quadrature_budget(double tolerance, bool single);

template <typename T>
Image project_by_quadrature(const SpectrumGrid<T>& grid, const Kernel& kernel,
                            const VolumeGeometry& geom, const View& view,
                            const ProjectOptions& options, double tolerance, int threads,
                            std::size_t memory_limit, ProjectStats* stats);

}  // namespace fvr::detail
