// A persistent pool of workers behind parallel_for: no thread is created per call.
#include "fvr/threads.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace fvr {

namespace {

thread_local bool in_worker = false;

class Pool {
 public:
  static Pool& instance() {
    static Pool pool(hardware_threads() - 1);
    return pool;
  }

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
    in_worker = true;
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

}  // namespace

int hardware_threads() {
  return std::max(1u, std::thread::hardware_concurrency());
}

void parallel_for(std::int64_t n, int threads,
                  const std::function<void(std::int64_t, std::int64_t)>& body) {
  if (n <= 0) return;
  const int t =
      static_cast<int>(std::min<std::int64_t>(threads > 0 ? threads : hardware_threads(), n));
  if (t == 1 || in_worker) {
    body(0, n);
    return;
  }
  // Dynamic chunks: several per thread so uneven work balances
  const std::int64_t chunk = std::max<std::int64_t>(1, n / (8 * t));
  std::atomic<std::int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const std::function<void()> worker = [&] {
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
  if (t > hardware_threads()) {
    // More threads than cores were asked for: honour it with threads of their own
    std::vector<std::thread> extra;
    for (int i = 1; i < t; ++i) extra.emplace_back(worker);
    worker();
    for (auto& th : extra) th.join();
  } else if (!Pool::instance().run(t - 1, worker)) {
    worker();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace fvr
