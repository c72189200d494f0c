// The adjoint of the resampler: the samples of a view's half slice listed with the factor the
// forward multiplies each gathered value by, and the kernel-weighted spread of values onto the
// stored half spectrum (the transpose of gather.h's interpolation). Back-projection and direct
// Fourier reconstruction are built on it. Internal.
#pragma once

#include <cmath>
#include <complex>
#include <cstddef>
#include <vector>

#include "fvr/kernel.h"
#include "resample/spectrum_grid.h"
#include "view/view_slice.h"

namespace fvr::detail {

// One line sample of a view's half slice (k1 in [0, L1/2]), as slice.cpp's resample_row forms
// it: slice value += factor * (mirrored ? conj(g) : g), g the kernel-weighted sum of the
// stored spectrum around kappa.
struct SliceSample {
  Vec3 kappa;                   // index frequency, kappa.x >= 0
  bool mirrored;                // the slice point is -kappa
  int k1;                       // column of the half slice
  int k2;                       // its line (-L2/2 .. L2/2)
  std::size_t index;            // j (L1/2 + 1) + k1: where in the half slice it goes
  std::complex<double> factor;  // row phase x column phase x scale x line weight x face weight
  double weight;                // line weight x face weight: factor / weight has modulus scale
  double density;               // its weight among the samples of the whole spectrum (gridding)
};

// Every line sample of the slice, in the order of the forward (rows j, their lines, k1); with
// a radius, only those whose image frequency (k1 d1, k2 d2) lies within it.
std::vector<SliceSample> slice_sample_list(const SliceGrid& s, int threads = 1,
                                           double radius = HUGE_VAL);

// Adds value[i] times the kernel's taps around samples[i].kappa to the grid's stored columns
// (the ghost columns included), for the taps whose z index is in [z0, z1): threads that own
// disjoint slabs of z spread the same samples without locks. With `second`, density[i] is
// spread onto it with the same taps in the same pass.
template <typename T>
void spread(SpectrumGrid<T>& grid, const Kernel& kernel, const std::vector<SliceSample>& samples,
            const std::complex<T>* values, long z0, long z1, SpectrumGrid<T>* second = nullptr,
            const T* density = nullptr);

// The kernel-weighted sums of the grid at the samples (the forward's gather; ghosts filled).
template <typename T>
void gather(const SpectrumGrid<T>& grid, const Kernel& kernel,
            const std::vector<SliceSample>& samples, std::complex<T>* out, int threads = 1);

// The adjoint of filling the Hermitian ghost columns: each ghost's content added, conjugated,
// to the stored sample it copies (`conjugate` false for a real-valued density).
template <typename T>
void fold_ghosts(SpectrumGrid<T>& grid, int threads, bool conjugate = true);

}  // namespace fvr::detail
