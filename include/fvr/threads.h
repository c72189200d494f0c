// A persistent pool of worker threads and a parallel for over an index range.
#pragma once

#include <cstdint>
#include <functional>

namespace fvr {

// Number of threads to use when the caller asks for 0 ("all").
int hardware_threads();

// Runs body(begin, end) over [0, n) split into chunks, on up to `threads` threads
// (0: hardware_threads()). The first exception thrown by a chunk is rethrown on the caller.
void parallel_for(std::int64_t n, int threads,
                  const std::function<void(std::int64_t begin, std::int64_t end)>& body);

}  // namespace fvr
