// Backprojection: the adjoint of the projection (in progress).
#include "fvr/backprojection.h"

#include "fvr/error.h"

namespace fvr {

struct Backprojection::Impl {};

Backprojection::Backprojection(const VolumeGeometry&, const SpectrumOptions&) {
  throw Error("backprojection is not available yet");
}
Backprojection::~Backprojection() = default;
Backprojection::Backprojection(Backprojection&&) noexcept = default;
Backprojection& Backprojection::operator=(Backprojection&&) noexcept = default;

}  // namespace fvr
