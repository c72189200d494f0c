// Filter files: a designed resampling filter (fvr filter design) as JSON, read back for
// rendering (render --kernel-file).
#pragma once

#include <string>
#include <utility>

#include "fvr/kernel.h"

namespace fvr::io {

// What `fvr filter design` makes: a POCS filter (designed here, `iterations` at most) or a
// Hamming-windowed sinc, of `width` taps per axis, for zero padding `pad` (oversampling 1 + pad).
struct FilterDesignRequest {
  std::string method = "pocs";  // "pocs" or "hamming-sinc"
  int width = 4;
  int iterations = 20000;
  double pad = 1.0;
};

// Designs the filter and writes it atomically as JSON: method, width, padding, for POCS
// iterations, residuals, period and cosines, and for every filter its taps [u, K(u)], spatial
// response [x, K^(x)/K^(0)] and premultiplication [x, K^(0)/K^(x)]. Returns the kernel.
// Throws fvr::UsageError for an unknown method or a negative padding.
Kernel write_filter_file(const FilterDesignRequest& request, const std::string& path);

// Reads a filter file: the kernel and the oversampling (1 + padding) it was designed for.
// Throws fvr::Error for a missing file, fvr::UsageError for one that is not a filter file.
std::pair<Kernel, double> read_filter_file(const std::string& path);

}  // namespace fvr::io
