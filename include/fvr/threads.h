// A persistent pool of worker threads and a parallel for over an index range.
#pragma once

#include <cstdint>
#include <functional>

namespace fvr {

// Number of threads to use when the caller asks for 0 ("all"): the CPUs this process may run
// on (its affinity mask, as taskset or a container's cpuset sets it), or the hardware's
// thread count where the mask cannot be read.
int hardware_threads();

// Runs body(begin, end) over [0, n) split into chunks, on up to `threads` threads
// (0: hardware_threads()). The first exception thrown by a chunk is rethrown on the caller.
// Safe to call from several threads at once (a caller that finds the pool busy runs its chunks
// itself) and from inside a body (the nested loop runs on the thread that calls it).
void parallel_for(std::int64_t n, int threads,
                  const std::function<void(std::int64_t begin, std::int64_t end)>& body);

}  // namespace fvr
