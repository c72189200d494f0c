// Wiener filtering for direct Fourier reconstruction through CTFs (internal).
//
// An image's spectrum at frequency k is G = c P + N: the projection's spectrum P times the
// image's CTF c, plus noise. Where views' samples meet on the grid, the estimate of P that
// minimises the expected squared error, signal of power S and noise of power s^2 at k, is
//   P = sum_j K_j c_j G_j / (sum_j K_j c_j^2 + lambda),   lambda = s^2 / S,
// each sample an observation weighted by the kernel K_j at the grid point. The sums are
// gridded (two grids, N and C) and divided on the grid: a ratio of local sums, which evens
// out the planes' density itself.
//
// lambda comes either from a stated SNR = S / s^2 of the images (lambda = n K(0) / SNR, n
// samples of the twice-wider image transform to one independent observation) or from the data
// themselves, per shell of |k|, as RELION's refinement takes it: the views split into two
// half-sets, each reconstructed without the term, their Fourier shell correlation F gives the
// full map's SNR 2F / (1 - F), and lambda = mean(C) (1 - F) / (2 F) over the shell (the
// unregularised map N / C has noise of power s^2 / C). Clean data (F near 1) are barely
// regularised; a shell of noise (F <= 0) is dropped.
#pragma once

#include <vector>

#include "fvr/geometry.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"

namespace fvr::detail {

// The Wiener term by shell of |k| (cycles per world unit).
struct WienerTerm {
  double step = 0;             // shell width; 0: one value for every k
  std::vector<double> lambda;  // shell i: |k| in [(i - 1/2), (i + 1/2)) step; infinite: drop
  double at(double k) const;
};

// The half-sets' Fourier shell correlation and the term it gives, from each half-set's gridded
// sums N (sum K c G) and C (sum K c^2, real part), their edge columns paired; C_a + C_b is the
// full data's. `fsc` receives the correlation per shell.
template <typename T>
WienerTerm half_set_term(const SpectrumGrid<T>& Na, const SpectrumGrid<T>& Ca,
                         const SpectrumGrid<T>& Nb, const SpectrumGrid<T>& Cb,
                         const VolumeGeometry& geom, double step, int threads,
                         std::vector<double>& fsc);

// World frequency |eta| of a grid's stored points (x, y, z), x in [0, M_x / 2].
class GridFrequency {
 public:
  GridFrequency(const VolumeGeometry& geom, const std::array<long, 3>& padded);
  double operator()(long x, long y, long z) const;

 private:
  Mat3 map_;  // D^-T diag(1 / spacing): index frequency to world frequency
  std::array<long, 3> padded_;
};

}  // namespace fvr::detail
