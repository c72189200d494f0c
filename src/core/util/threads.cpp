// A persistent pool of workers behind parallel_for: no thread is created per call.
#include "fvr/threads.h"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace fvr {

namespace {

// True while this thread runs chunks of a parallel_for (pool worker, caller or extra thread):
// a parallel_for called from a body then runs inline, so nesting never waits on the pool.
thread_local bool in_parallel = false;

class Pool {
 public:
  static Pool& instance() {
    static Pool pool(hardware_threads() - 1);
    return pool;
  }

  int workers() const { return static_cast<int>(workers_.size()); }

  // Runs the job on `helpers` workers plus the caller; false if the pool is busy with another
  // caller's job (the caller then runs it alone).
  bool run(int helpers, const std::function<void()>& job) {
    std::unique_lock busy(busy_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    {
      std::lock_guard lock(mutex_);
      job_ = &job;
      wanted_ = std::min<int>(helpers, static_cast<int>(workers_.size()));
      active_ = wanted_;
      ++generation_;
    }
    wake_.notify_all();
    job();
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return active_ == 0; });
    job_ = nullptr;
    return true;
  }

  ~Pool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

 private:
  explicit Pool(int n) {
    for (int i = 0; i < n; ++i) workers_.emplace_back([this] { loop(); });
  }

  void loop() {
    unsigned long seen = 0;
    for (;;) {
      const std::function<void()>* job;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || (generation_ != seen && wanted_ > 0); });
        if (stop_) return;
        seen = generation_;
        --wanted_;
        job = job_;
      }
      (*job)();
      std::lock_guard lock(mutex_);
      if (--active_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex busy_, mutex_;
  std::condition_variable wake_, done_;
  const std::function<void()>* job_ = nullptr;
  unsigned long generation_ = 0;
  int wanted_ = 0, active_ = 0;
  bool stop_ = false;
};

// CPUs in this thread's affinity mask (inherited from the process), 0 if it cannot be read.
int affinity_cpus() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return CPU_COUNT(&set);
  // More CPUs than a cpu_set_t holds: ask again with a larger set
  for (int cpus = 2 * CPU_SETSIZE; cpus <= (1 << 20); cpus *= 2) {
    cpu_set_t* big = CPU_ALLOC(cpus);
    if (!big) return 0;
    const std::size_t bytes = CPU_ALLOC_SIZE(cpus);
    const int count = sched_getaffinity(0, bytes, big) == 0 ? CPU_COUNT_S(bytes, big) : -1;
    CPU_FREE(big);
    if (count >= 0) return count;
  }
  return 0;
}

}  // namespace

int hardware_threads() {
  if (const int cpus = affinity_cpus(); cpus > 0) return cpus;
  return std::max(1u, std::thread::hardware_concurrency());
}

void parallel_for(std::int64_t n, int threads,
                  const std::function<void(std::int64_t, std::int64_t)>& body) {
  if (n <= 0) return;
  const int t =
      static_cast<int>(std::min<std::int64_t>(threads > 0 ? threads : hardware_threads(), n));
  if (t == 1 || in_parallel) {
    body(0, n);
    return;
  }
  // Dynamic chunks: several per thread so uneven work balances
  const std::int64_t chunk = std::max<std::int64_t>(1, n / (8 * t));
  std::atomic<std::int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const std::function<void()> worker = [&] {
    const bool outer = std::exchange(in_parallel, true);
    for (;;) {
      const std::int64_t b = next.fetch_add(chunk);
      if (b >= n) break;
      try {
        body(b, std::min(n, b + chunk));
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
    in_parallel = outer;
  };
  Pool& pool = Pool::instance();
  if (t - 1 > pool.workers()) {
    // More threads than the pool holds were asked for: honour it with threads of their own
    std::vector<std::thread> extra;
    for (int i = 1; i < t; ++i) extra.emplace_back(worker);
    worker();
    for (auto& th : extra) th.join();
  } else if (!pool.run(t - 1, worker)) {
    worker();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace fvr
