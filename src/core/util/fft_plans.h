// The process's one cache of FFTW plans for the transforms every view, back-projection and
// tilt series repeats (internal): a plan per kind, precision and size, made once on arrays of
// its own and executed on the callers' FFTW arrays of the same layout. The cache is bounded; a
// plan it drops lives on while a caller still holds it.
#pragma once

#include <cstddef>
#include <memory>

#include "util/fft.h"

namespace fvr::detail {

enum class FftKind {
  c2r_2d,           // n0 x n1 half spectrum to n0 x n1 real, out of place
  r2c_2d,           // n0 x n1 real to its half spectrum, out of place
  r2c_1d,           // n0 real to n0 / 2 + 1, out of place (n1 = 1)
  c2c_2d_backward,  // n0 x n1 complex, in place
};

// The plan of a transform, made on first use; throws fvr::Error when FFTW cannot plan it.
template <typename T>
std::shared_ptr<const Plan<T>> fft_plan(FftKind kind, int n0, int n1 = 1);

// How many plans the cache holds at most per precision, and holds now (both precisions).
inline constexpr std::size_t kFftPlanCapacity = 64;
std::size_t fft_plans_cached();

}  // namespace fvr::detail
