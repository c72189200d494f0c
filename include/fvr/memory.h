// Memory accounting: what the machine can give, and refusing requests that would not fit.
#pragma once

#include <cstddef>
#include <string>

namespace fvr {

// Physical memory available to this process now (MemAvailable, bounded by a cgroup limit).
std::size_t available_memory();

// "1.5 GiB", "320 MiB".
std::string format_bytes(double bytes);

// Throws fvr::Error "<what> needs X, but only Y is available" when bytes > limit
// (limit 0: available_memory()).
void require_memory(double bytes, std::size_t limit, const std::string& what);

// Peak resident set size of this process so far.
std::size_t peak_rss();

}  // namespace fvr
