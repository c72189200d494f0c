// What one projection is asked for (ProjectOptions) and what it reports (ProjectStats): the
// vocabulary of Spectrum::project and of everything that renders views.
#pragma once

#include <cstddef>

#include "fvr/ctf.h"
#include "fvr/filter.h"
#include "fvr/lighting.h"

namespace fvr {

// Options for one projection.
struct ProjectOptions {
  FrequencyFilter filter;
  int level = 0;  // 0: full resolution
  // Energy thresholding (paper section 6): skip the slice samples that fall in the 8^3 bricks
  // of the spectrum whose energies, smallest first, add up to at most this fraction of the
  // total. 0: exact.
  double energy_threshold = 0;
  // Bytes this projection may allocate (its slice and tables); 0: the spectrum's memory limit.
  // A server bounds what one request may take with it.
  std::size_t memory_limit = 0;
  // Depth cueing and shading (Fourier spectra only; not with energy thresholding).
  Lighting lighting;
  // The microscope's contrast transfer function on the image (the Gauss rule only).
  Ctf ctf;
  // 1 or 2: the image's derivative along its x axis (columns) or its y axis (rows, downwards),
  // per world unit, instead of the image: each node of the Gauss rule times 2 pi i k (the rule
  // only; not with lighting or phase flipping). 0: the image.
  int derivative = 0;
};

// What a projection did, for energy thresholding.
struct ProjectStats {
  double skipped_fraction = 0;  // of the slice samples inside the volume's band
  // Upper bound of max |error| / max |image| caused by the skipped samples: the sum of their
  // largest possible magnitudes (kernel L1 norm cubed x the largest spectrum value near them).
  double error_bound = 0;
  // the lattice (Quadrature::lattice): its 2-D transform's period (shorter axis), world units
  double period = 0;
  // Whether the view's rule bounds its error within the spectrum's tolerance: the Gauss rule's
  // does (a view it cannot afford fails instead); the lattice bounds none, so false where a
  // tolerance, or the default's, was asked of it (it holds on band-limited volumes alone).
  bool tolerance_met = true;
  std::size_t nodes = 0;  // Gauss quadrature (Quadrature::gauss): the view's nodes
};

}  // namespace fvr
