// What a Fourier view's projection is made from, exposed for testing the resampler against an
// independent computation: the slice samples before the 2-D inverse transform, and the stored
// spectrum samples they are interpolated from. Internal.
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <vector>

#include "fvr/filter.h"
#include "fvr/kernel.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/spectrum_grid.h"

namespace fvr::detail {

// The Hermitian half of a view's slice: row j (k2 = j for j < L2/2, j - L2 above; the row
// j = L2/2 holds half of each of the lines k2 = -L2/2 and +L2/2), columns k1 = 0 .. L1/2, at
// samples[j * (L1/2 + 1) + k1]. Scaled and phased so that the image is its real inverse
// transform: pixel (a, b) = sum over k of sample(k) exp(2 pi i (k1 a / L1 + k2 b / L2)).
struct SliceSamples {
  int L1 = 0, L2 = 0;
  std::vector<std::complex<double>> samples;
};

// The lattice's slice samples of `view` at the spectrum's period (Settings::period), as
// project() makes them before its inverse transform under Quadrature::lattice. Fourier spectra
// only; no energy thresholding.
SliceSamples slice_samples(const Spectrum& spectrum, const View& view,
                           const ProjectOptions& options = {});

// The stored spectrum sample G(m) of a Fourier spectrum (SpectrumGrid), any m: periodic in
// every axis, the half not stored by its Hermitian symmetry G(-m) = conj G(m).
std::complex<double> stored_sample(const Spectrum& spectrum, std::array<long, 3> m);

// Per precision (slice.cpp).
template <typename T>
SliceSamples slice_samples(const TransformPlan& plan, const SpectrumGrid<T>& G, const View& view,
                           const ProjectOptions& options);

}  // namespace fvr::detail
