// Reconstruction from projections (in progress).
#include "fvr/reconstruction.h"

#include "fvr/error.h"

namespace fvr {

std::string to_string(ReconstructionMethod m) {
  return m == ReconstructionMethod::fourier ? "fourier" : "cg";
}

Volume reconstruct(const VolumeGeometry&, const std::vector<View>&, const std::vector<Image>&,
                   const ReconstructionOptions&, ReconstructionReport*) {
  throw Error("reconstruction is not available yet");
}

}  // namespace fvr
