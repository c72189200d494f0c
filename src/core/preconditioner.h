// The preconditioner of the least-squares reconstruction: an approximate inverse of A^T A as a
// filter on the grid's periodic spectrum (internal).
//
// A^T A (project, then back-project) weighs a frequency k of the grid by how many views' central
// planes pass through it: view u's plane {k : d_u . k = 0} is a ridge about 1 / L_u thick, L_u
// the grid's extent along d_u (the volume's support blurs the plane by that much). So
// A^T A ~ density(k) = sum_u max(0, 1 - L_u |d_u . k|) and the filter is 1 / (density + floor),
// the floor 1 % of the views: large where few planes pass (the gaps between random views, high
// frequencies), small near the origin, which every plane crosses. Its symbol is real, even and
// positive, so the filter is symmetric positive definite and conjugate gradients keep their
// solution; only how fast they get there changes.
#pragma once

#include <complex>
#include <vector>

#include "fft.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::detail {

class PlaneDensityPreconditioner {
 public:
  PlaneDensityPreconditioner(const VolumeGeometry& grid, const std::vector<View>& views,
                             int threads);
  // out = P in (voxel order, x fastest); in and out may be the same vector.
  void apply(const std::vector<double>& in, std::vector<double>& out) const;
  // What it holds: the padded real grid of the in-place transform and the symbol.
  static double bytes(const VolumeGeometry& grid);

 private:
  long n_[3];
  int threads_;
  std::vector<float> symbol_;  // (n_x / 2 + 1) n_y n_z, 1 / (N (density + floor))
  FftwArray<double> buffer_;   // 2 (n_x / 2 + 1) reals per row
  Plan<double> forward_, backward_;
};

}  // namespace fvr::detail
