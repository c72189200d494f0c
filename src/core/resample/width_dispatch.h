// The runtime kernel width to the resampler compiled for it, once per view. Internal.
#pragma once

#include <string>
#include <type_traits>
#include <utility>

#include "fvr/error.h"
#include "resample/taps.h"

namespace fvr::detail {

// kMaxWidth (taps.h) is the widest kernel in both precisions: float stays faster than double at
// every width (bench/results/design-choices.txt), so float is not capped below it.

// No function for a width is a broken invariant of the library (the kernels check their
// widths): an fvr::Error that says so, never a null function.
[[noreturn]] inline void no_resampler(int width) {
  throw Error("internal error: no resampler compiled for kernel width " + std::to_string(width) +
              " (widths 1 to " + std::to_string(kMaxWidth) +
              "); please report it with the command that caused it");
}

// make(std::integral_constant<int, W>{}) for W = width, one of 1 .. MaxWidth.
template <int MaxWidth, typename Make>
auto dispatch_width(int width, Make make) {
  using Fn = decltype(make(std::integral_constant<int, 1>{}));
  Fn fn = nullptr;
  [&]<int... Ws>(std::integer_sequence<int, Ws...>) {
    ((width == Ws + 1 ? (fn = make(std::integral_constant<int, Ws + 1>{}), 0) : 0), ...);
  }
  (std::make_integer_sequence<int, MaxWidth>{});
  if (!fn) no_resampler(width);
  return fn;
}

// The widths the resamplers (gathers and spreads, cloned per instruction set) are compiled for
// one by one: every width the accuracy table and the kernels' defaults choose. The others (9,
// 11 to kMaxWidth, only by an explicit --kernel-width) share the function compiled for W = 0,
// which takes the width from the tap tables at run time on vectors of padded_width(0) lanes,
// their padded width too. Measured in docs/performance.md ("Compiled widths").
using CompiledWidths = std::integer_sequence<int, 1, 2, 3, 4, 5, 6, 7, 8, 10>;

// Every width has a function: compiled for it, or loading as many lanes as W = 0 does.
static_assert([]<int... Ws>(std::integer_sequence<int, Ws...>) {
  for (int w = 1; w <= kMaxWidth; ++w)
    if (!((w == Ws) || ...) && padded_width(w) != padded_width(0)) return false;
  return true;
}(CompiledWidths{}));

// The packed tap tables hold every width compiled one by one.
static_assert([]<int... Ws>(std::integer_sequence<int, Ws...>) {
  return ((packed_lanes(Ws) <= kPackedStride) && ...);
}(CompiledWidths{}));

// make(std::integral_constant<int, W>{}) for W = width if it is one of CompiledWidths, else for
// W = 0.
template <typename Make>
auto dispatch_resampler_width(int width, Make make) {
  using Fn = decltype(make(std::integral_constant<int, 1>{}));
  Fn fn = nullptr;
  [&]<int... Ws>(std::integer_sequence<int, Ws...>) {
    ((width == Ws ? (fn = make(std::integral_constant<int, Ws>{}), 0) : 0), ...);
  }
  (CompiledWidths{});
  if (!fn && width >= 1 && width <= kMaxWidth && padded_width(width) == padded_width(0))
    fn = make(std::integral_constant<int, 0>{});
  if (!fn) no_resampler(width);
  return fn;
}

}  // namespace fvr::detail
