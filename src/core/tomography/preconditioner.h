// The preconditioner of the least-squares reconstruction: an approximate inverse of A^T A as a
// filter on the grid's periodic spectrum (internal).
//
// A^T A (project, then back-project) weighs a frequency k of the grid by the views' central
// planes through it: view u's plane {k : d_u . k = 0}, blurred by the volume's support along
// the rays, is a ridge of height L_u and width 1 / L_u, L_u the longest ray through the grid
// along d_u (for a slab viewed obliquely, its thickness over the cosine, not its shadow). So
// A^T A ~ density(k) = sum_u L_u max(0, 1 - L_u |d_u . k|), and the filter is
// 1 / (density + floor), the floor 1 % of the density at the origin: large where few planes
// pass (the gaps between random views, the wedge a limited tilt range leaves, high
// frequencies), small near the origin, which every plane crosses. The symbol is real, positive
// and even (at the Nyquist frequencies, which are their own aliases, averaged over both signs),
// so the filter is symmetric positive definite: conjugate gradients keep their solution and
// only how fast they get there changes.
#pragma once

#include <vector>

#include "fvr/view.h"
#include "fvr/volume.h"
#include "util/fft.h"

namespace fvr::detail {

class Preconditioner {
 public:
  Preconditioner(const VolumeGeometry& grid, const std::vector<View>& views, int threads);
  // out = P in (voxel order, x fastest); in and out may be the same vector. Not reentrant: one
  // workspace.
  void apply(const std::vector<double>& in, std::vector<double>& out);
  // The symbol at the half spectrum's index (x, y, z), x <= n_x / 2 (a test's window on it).
  double symbol(long x, long y, long z) const;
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
