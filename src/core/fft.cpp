// FFTW's process-wide setup: a thread-safe planner and its parallel loops on fvr's pool.
#include "fft.h"

#include <atomic>
#include <mutex>

#include "fvr/threads.h"

namespace fvr::detail {

namespace {

// Threads the plan this thread executes may use (FftwThreads); 0: all.
thread_local int execute_threads = 0;

std::atomic<std::uint64_t> parallel_loops{0};

struct Jobs {
  void* (*work)(char*);
  char* data;
  std::size_t size;
};

// FFTW's parallel loop: work(jobdata + i * elsize) for every i in [0, njobs), returning when
// all are done. On the pool, within the executing caller's threads; inline inside another
// parallel_for (a plan executed by a pool job, or FFTW's own nested loops). Nothing here may
// throw into FFTW's C frames: a failure to run the jobs terminates.
void run_jobs(void* (*work)(char*), char* jobdata, std::size_t elsize, int njobs,
              void* /*data*/) noexcept {
  parallel_loops.fetch_add(1, std::memory_order_relaxed);
  const Jobs jobs{work, jobdata, elsize};
  parallel_for(njobs, execute_threads, [&jobs](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i)
      jobs.work(jobs.data + static_cast<std::size_t>(i) * jobs.size);
  });
}

}  // namespace

void fftw_setup() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!fftw_init_threads() || !fftwf_init_threads())
      throw Error("FFTW could not initialise its threads");
    fftw_make_planner_thread_safe();
    fftwf_make_planner_thread_safe();
    fftw_threads_set_callback(run_jobs, nullptr);
    fftwf_threads_set_callback(run_jobs, nullptr);
    // The planner's thread count is one global setting, written outside the planner's lock:
    // set once here, never per plan. A plan splits its loops into at most this many jobs, and
    // each execute call decides how many threads run them (FftwThreads).
    const int threads = hardware_threads();
    fftw_plan_with_nthreads(threads);
    fftwf_plan_with_nthreads(threads);
  });
}

std::uint64_t fftw_parallel_loops() {
  return parallel_loops.load(std::memory_order_relaxed);
}

FftwThreads::FftwThreads(int threads) : saved_(execute_threads) {
  execute_threads = threads;
}

FftwThreads::~FftwThreads() {
  execute_threads = saved_;
}

}  // namespace fvr::detail
