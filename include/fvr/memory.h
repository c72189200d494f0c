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

// Uninitialised memory for a large array, 2 MiB-aligned and advised to use transparent huge
// pages: its first touch then faults once per 2 MiB instead of once per 4 KiB page, and its
// scattered loads miss the TLB less. Release it with std::free; throws std::bad_alloc.
void* allocate_huge_pages(std::size_t bytes);

}  // namespace fvr
