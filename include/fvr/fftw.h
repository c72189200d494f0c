// FFTW as the library uses it, for callers: the wisdom of its measured plans (kept between runs),
// how plans were made, the sizes its transforms take, and the yardstick of a view's cost.
#pragma once

#include <cstdint>
#include <string>

#include "fvr/settings.h"

namespace fvr {

// FFTW's wisdom, the plans it has measured, as its own text (one per precision): what a
// caller keeps between runs (fvr's command line in its cache folder). Import returns false
// when a text is not wisdom (nothing of it imported); export gives all wisdom held now.
struct FftwWisdom {
  std::string single_precision, double_precision;
};
bool import_fftw_wisdom(const FftwWisdom& wisdom);
FftwWisdom export_fftw_wisdom();
// How the 3-D transforms of this process were planned so far: counts of plans made from
// wisdom, measured, and estimated.
struct FftwPlanCounts {
  int from_wisdom = 0, measured = 0, estimated = 0;
};
FftwPlanCounts fftw_plan_counts();

// Smallest size >= n of the form 2^a 3^b 5^c that is even.
std::int64_t fft_size(std::int64_t n);

// The yardstick of a view's cost: FFTW's complex-to-real transform of a width x height image
// (a view's last step, planned as a view plans it) in this precision on `threads` threads (0:
// all), the median of `repeats` runs after one to warm up, in milliseconds. Throws
// fvr::UsageError for a size or count below 1 and fvr::Error when the arrays do not fit.
double inverse_fft_2d_ms(int width, int height, Precision precision, int threads, int repeats);

}  // namespace fvr
