// The runtime kernel width to the resampler compiled for it, once per view. Internal.
#pragma once

#include <string>
#include <type_traits>
#include <utility>

#include "fvr/error.h"

namespace fvr::detail {

// Widest kernel the resamplers are compiled for (Kernel's widest), in both precisions: float
// stays faster than double at every width (per-view medians, 96^3 blobs, 192x192 image, pad 2,
// 2 threads, AMD EPYC: 2.0 against 2.7 ms at width 2, 5.0 against 5.7 at 8, 10.6 against
// 18.5 at 16), so float is not capped below it.
constexpr int kMaxWidth = 16;

// make(std::integral_constant<int, W>{}) for W = width, one of 1 .. MaxWidth. No
// instantiation for the width is a broken invariant of the library (the kernels check their
// widths): an fvr::Error that says so, never a null function.
template <int MaxWidth, typename Make>
auto dispatch_width(int width, Make make) {
  using Fn = decltype(make(std::integral_constant<int, 1>{}));
  Fn fn = nullptr;
  [&]<int... Ws>(std::integer_sequence<int, Ws...>) {
    ((width == Ws + 1 ? (fn = make(std::integral_constant<int, Ws + 1>{}), 0) : 0), ...);
  }
  (std::make_integer_sequence<int, MaxWidth>{});
  if (!fn)
    throw Error("internal error: no resampler compiled for kernel width " + std::to_string(width) +
                " (widths 1 to " + std::to_string(MaxWidth) +
                "); please report it with the command that caused it");
  return fn;
}

}  // namespace fvr::detail
