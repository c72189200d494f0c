// The library's own view of a Spectrum's state: its plan and its Fourier grid, for the paths
// that read the grid beyond what Spectrum's members offer (pose derivatives). Internal.
#pragma once

#include "fvr/spectrum.h"
#include "resample/spectrum_grid.h"
#include "resample/transform_plan.h"

namespace fvr::detail {

const TransformPlan& spectrum_plan(const Spectrum& spectrum);
// The Fourier grid of precision T; null for a Hartley spectrum or one of the other precision.
template <typename T>
const SpectrumGrid<T>* fourier_grid(const Spectrum& spectrum);

}  // namespace fvr::detail
