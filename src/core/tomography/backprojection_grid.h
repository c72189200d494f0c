// The accumulator of back-projection and direct Fourier reconstruction: a half spectrum laid
// out like the projection's (spectrum_grid.h), views spread onto it, finished once into a
// volume. Internal.
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/kernel.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"
#include "tomography/spread.h"
#include "view/view_slice.h"

namespace fvr::detail {

// Throws fvr::UsageError unless a grid geometry is usable (sizes, spacing, direction).
void check_grid(const VolumeGeometry& grid);

template <typename T>
struct AdjointGrid {
  // Checks the memory (throwing before allocating), lays out and zeroes the half spectrum.
  explicit AdjointGrid(const TransformPlan& plan);

  // The slice of a view at the settings' fixed period (checked and costed first).
  SliceGrid slice(const View& view) const;
  // The image zero-extended to the slice's period and real-to-complex transformed.
  template <typename S>
  void image_spectrum(const SliceGrid& s, const View& view, const S* pixels,
                      FftwArray<std::complex<T>>& half);
  // Spreads values at the samples, all threads (each its slab of z); with `second`, the
  // densities onto it with the same taps.
  void spread_all(const std::vector<SliceSample>& samples,
                  const std::vector<std::complex<T>>& values, SpectrumGrid<T>* second = nullptr,
                  const std::vector<T>* density = nullptr);
  // Adds the adjoint of one view's projection of `pixels` (through its CTF where enabled, of its
  // derivative along x or y for derivative 1 or 2: the Gauss rule only).
  template <typename S>
  void add_adjoint(const View& view, const S* pixels, const Ctf& ctf = {}, int derivative = 0);
  // Folds the ghosts, undoes the centring phase, inverse transforms, crops, premultiplies and
  // scales by output_scale into out (voxel_count values). `adjoint`: the transpose of the
  // forward transform (columns 0 < m_x < M_x/2 halved); otherwise the unnormalised inverse DFT
  // of the spectrum the spread samples and their mirrors make. `fold`: the ghosts are still to
  // be folded. Frees the grid.
  template <typename Out>
  void finish(Out* out, bool adjoint, bool fold = true);

  TransformPlan plan;  // the grid's geometry, settings, kernel, threads, limit and tolerance
  double output_scale = 1;
  SpectrumGrid<T> grid;
};

}  // namespace fvr::detail
