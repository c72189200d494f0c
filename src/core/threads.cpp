#include "fvr/threads.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace fvr {

int hardware_threads() {
  return std::max(1u, std::thread::hardware_concurrency());
}

void parallel_for(std::int64_t n, int threads,
                  const std::function<void(std::int64_t, std::int64_t)>& body) {
  if (n <= 0) return;
  const int t =
      static_cast<int>(std::min<std::int64_t>(threads > 0 ? threads : hardware_threads(), n));
  if (t == 1) {
    body(0, n);
    return;
  }
  // Dynamic chunks: several per thread so uneven work balances.
  const std::int64_t chunk = std::max<std::int64_t>(1, n / (8 * t));
  std::atomic<std::int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&] {
    for (;;) {
      const std::int64_t b = next.fetch_add(chunk);
      if (b >= n) return;
      try {
        body(b, std::min(n, b + chunk));
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < t; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace fvr
