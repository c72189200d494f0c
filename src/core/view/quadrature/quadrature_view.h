// A view as a quadrature (docs/math.md, "The view as a quadrature"): the slice region's
// Gauss-Legendre rule (slice_rule.h), the spectrum interpolated at its nodes, the image formed
// from them by the non-uniform transform (image_transform.h). Its node counts depend on the
// view's geometry and the tolerance alone, so the projection is one linear map of the voxels,
// exact to the tolerance at any view of any volume. Internal.
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <vector>

#include "fvr/filter.h"
#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/projection.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"
#include "resample/transform_plan.h"
#include "view/quadrature/slice_rule.h"

namespace fvr::detail {

// The tolerance's shares: the kernel's (the spectrum's settings, docs/accuracy.md), the
// quadrature's and the image transform's.
struct QuadratureBudget {
  double rule = 0, image = 0;
};
QuadratureBudget quadrature_budget(double tolerance, bool single);
// The plan's: its tolerance in the precision of T.
template <typename T>
QuadratureBudget quadrature_budget(const TransformPlan& plan) {
  return quadrature_budget(plan.tolerance, sizeof(T) == 4);
}

// A view's nodes with what the forward multiplies the spectrum gathered at each by: its weight,
// the voxel volume, the phase that moves the transform's origin from the centre voxel to the
// image's centre pixel, and the options' weights (a level's taper, a filter's response). A
// level keeps the core of the band, in pieces split where its taper bends (the integrand is
// smooth in each); a filter or taper widens the projection, so the bandwidths grow by the
// reach of its spatial kernel. Checks the memory `bytes_per_node` more per node would take (and
// the image transform's) against `memory_limit` before making them.
struct ViewNodes {
  SliceRegion region;                        // its outline and bandwidths (the options' included)
  SliceRule rule;                            // world frequency along e1, e2 (and the weights)
  std::vector<Vec3> kappa;                   // index frequency, either sign of kappa_x
  std::vector<double> t1, t2;                // cycles per pixel along e1, e2
  std::vector<std::complex<double>> factor;  // weights x voxel volume x centring phase
  std::size_t size() const { return factor.size(); }
};
// (`nodes` is filled in place: a caller that keeps it between views keeps its memory.)
void view_nodes(const VolumeGeometry& geom, const std::array<long, 3>& centre, const View& view,
                const ProjectOptions& options, const QuadratureBudget& budget,
                double bytes_per_node, double transform_bytes, std::size_t memory_limit,
                int threads, ViewNodes& nodes);

// A thread that projected a large view once keeps no more than 64 MiB of its nodes (with
// `value_bytes` more per node beside them): true when they were dropped.
bool trim_kept(ViewNodes& nodes, std::size_t value_bytes);

// The half-width of the square of image frequencies a view keeps: its band, or a level's core.
double view_band(const View& view, const ProjectOptions& options);

// The factors of n nodes at world frequencies (k1, k2) along e1, e2 of quadrature weights
// `weight` (view_nodes's): weight x voxel volume x the options' weights x the phase that moves
// the origin from the centre voxel to the image's centre pixel.
void node_factors(const VolumeGeometry& geom, const std::array<long, 3>& centre, const View& view,
                  const ProjectOptions& options, const double* k1, const double* k2,
                  const double* weight, std::size_t n, std::complex<double>* factor);

// What energy thresholding skipped: the nodes left zero, and the most they could have held (the
// sum of their largest possible magnitudes).
struct SkippedNodes {
  std::size_t count = 0;
  double bound = 0;
};

// A view's nodes and the spectrum at them (a Fourier or a Hartley grid's, lit where asked) times
// their factors: what the image transform takes. On a slab of a distributed grid, the nodes
// whose first z tap is another slab's are zero (the slabs' sums are the whole values).
// The memory is checked against `memory_limit` (the request's own when it sets one).
template <template <typename> class Grid, typename T>
SkippedNodes view_values(const TransformPlan& plan, const Grid<T>& grid, const View& view,
                         const ProjectOptions& options, std::size_t memory_limit, ViewNodes& nodes,
                         std::vector<std::complex<T>>& values);

// The image (height rows of width) from the values at the nodes.
template <typename T, typename P>
void image_from_values(const ViewNodes& nodes, const View& view, const QuadratureBudget& budget,
                       const std::complex<T>* values, int threads, P* pixels);

// The projection of a view into `pixels` (height rows of width, float or double), with every
// option of ProjectOptions (filters, levels, energy thresholds, depth cueing and shading on the
// same nodes; the Hartley grid has no energy thresholds or lighting); fills `stats` (the nodes,
// and for energy thresholds the share skipped and the bound of what they held) when given.
template <template <typename> class Grid, typename T, typename P>
void quadrature_image(const TransformPlan& plan, const Grid<T>& grid, const View& view,
                      const ProjectOptions& options, P* pixels, ProjectStats* stats = nullptr);

// The image transform's adjoint at n frequencies (t1, t2) in cycles per pixel (|t| <= 1/2):
// d_j = 2 sum_m pixels(m) conj(exp(2 pi i t_j . (m - centre))), so that the image's inner
// product with `pixels` is Re sum_j conj(d_j) c_j for the image of values c.
template <typename T, typename P>
void image_adjoint(const View& view, const QuadratureBudget& budget, const P* pixels,
                   const double* t1, const double* t2, std::size_t n, int threads,
                   std::complex<T>* d);

// quadrature_image's transpose: `values` (one per node, to be spread at |kappa|) is conj(factor)
// times the image transform's adjoint, conjugated for mirrored nodes.
template <typename T, typename P>
void quadrature_adjoint(const ViewNodes& nodes, const View& view, const QuadratureBudget& budget,
                        const P* pixels, int threads, std::vector<std::complex<T>>& values);

template <template <typename> class Grid, typename T>
Image project_by_quadrature(const TransformPlan& plan, const Grid<T>& grid, const View& view,
                            const ProjectOptions& options, ProjectStats* stats);

}  // namespace fvr::detail
