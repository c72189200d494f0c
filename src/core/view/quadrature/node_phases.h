// The phase that moves the transform's origin from the centre voxel to the image's centre pixel,
// at every node of a view: the one transcendental per node of the Gauss rule, computed by the
// C library's vector cosine and sine. Internal.
#pragma once

#include <complex>
#include <cstddef>

namespace fvr::detail {

// factor[j] *= exp(2 pi i (k1[j] r1 + k2[j] r2)) for j < n.
void apply_node_phases(const double* k1, const double* k2, double r1, double r2, std::size_t n,
                       std::complex<double>* factor);

}  // namespace fvr::detail
