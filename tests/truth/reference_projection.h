// An independent reference for the band-limited projection of a real volume at any view.
//
// It shares no numerics with the renderer: no 3-D spectrum, no resampling kernel, no
// premultiplication. The slice of the volume's spectrum on the view's frequency lattice is a
// 2-D type-1 non-uniform DFT of the voxels' positions projected onto the image plane:
//   F(k1 d e1 + k2 d e2) = v_vox sum_n f_n exp(-2 pi i d (k1 e1 + k2 e2) . x_n),
// computed in double by spreading the voxels onto a 2x oversampled image-plane grid with an
// exponential-of-semicircle kernel of width 12 (about 1e-11), one 2-D FFT and deconvolution.
// The slice is then cut to the Nyquist box (faces weighted 1/2) and to the image's Nyquist
// square (trapezoid weights 1/2 on its edge lines, 1/4 at the corners), and inverse
// transformed with a period of `period_factor` times the volume's largest side, which makes
// the fold of the projection's tails onto the image as small as wanted (it falls roughly
// five-fold per doubling on real volumes).
#pragma once

#include "fvr/image.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::reference {

// The band-limited projection at the pixels of `view` (float64 work, float pixels).
// Needs about 20 (2 period_factor side / ps)^2 bytes.
Image band_limited_projection(const Volume& volume, const View& view, double period_factor,
                              int threads = 0);

// Bytes band_limited_projection would allocate.
double reference_bytes(const Volume& volume, const View& view, double period_factor);

// max |a - b| / max |b| over the pixels.
double relative_error(const Image& a, const Image& b);

}  // namespace fvr::reference
