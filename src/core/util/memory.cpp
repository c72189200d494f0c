#include "fvr/memory.h"

#include <sys/mman.h>
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <sstream>

#include "fvr/error.h"

namespace fvr {

std::size_t available_memory() {
  std::size_t avail = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::size_t value;
  std::string unit;
  while (meminfo >> key >> value >> unit)
    if (key == "MemAvailable:") {
      avail = value * 1024;
      break;
    }
  // A cgroup v2 limit, when there is one, bounds it.
  std::ifstream cg("/sys/fs/cgroup/memory.max");
  std::string limit;
  if (cg >> limit && limit != "max") {
    std::size_t lim = std::stoull(limit), used = 0;
    std::ifstream cur("/sys/fs/cgroup/memory.current");
    cur >> used;
    if (lim > used && (avail == 0 || lim - used < avail)) avail = lim - used;
  }
  return avail;
}

std::string format_bytes(double bytes) {
  char buf[64];
  if (bytes >= 1024.0 * 1024 * 1024)
    std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / (1024.0 * 1024 * 1024));
  else if (bytes >= 1024.0 * 1024)
    std::snprintf(buf, sizeof buf, "%.0f MiB", bytes / (1024.0 * 1024));
  else
    std::snprintf(buf, sizeof buf, "%.0f KiB", bytes / 1024.0);
  return buf;
}

void require_memory(double bytes, std::size_t limit, const std::string& what) {
  const std::size_t lim = limit ? limit : available_memory();
  if (lim > 0 && bytes > static_cast<double>(lim))
    throw Error(what + " needs " + format_bytes(bytes) + " of memory, but only " +
                format_bytes(static_cast<double>(lim)) + " is available");
}

std::size_t peak_rss() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<std::size_t>(ru.ru_maxrss) * 1024;
}

void* allocate_huge_pages(std::size_t bytes) {
  constexpr std::size_t kPage = 2u << 20;
  const std::size_t rounded = (std::max<std::size_t>(bytes, 1) + kPage - 1) / kPage * kPage;
  void* p = std::aligned_alloc(kPage, rounded);
  if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  madvise(p, rounded, MADV_HUGEPAGE);
#endif
  return p;
}

}  // namespace fvr
