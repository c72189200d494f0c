// FFTW's process-wide setup: a thread-safe planner and its parallel loops on fvr's pool.
#include "util/fft.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "fvr/fftw.h"
#include "fvr/memory.h"
#include "fvr/settings.h"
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

namespace {
std::atomic<int> plans_from_wisdom{0}, plans_measured{0}, plans_estimated{0};
}  // namespace

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

void count_plan(PlanSource source) {
  (source == PlanSource::wisdom     ? plans_from_wisdom
   : source == PlanSource::measured ? plans_measured
                                    : plans_estimated)
      .fetch_add(1, std::memory_order_relaxed);
}

FftwThreads::FftwThreads(int threads) : saved_(execute_threads) {
  execute_threads = threads;
}

FftwThreads::~FftwThreads() {
  execute_threads = saved_;
}

}  // namespace fvr::detail

namespace fvr {

namespace {

template <typename T>
double time_c2r(int width, int height, int threads, int repeats) {
  const std::size_t half = (static_cast<std::size_t>(width) / 2 + 1) * height;
  detail::FftwArray<std::complex<T>> in(half);
  detail::FftwArray<T> out(static_cast<std::size_t>(width) * height);
  std::fill(in.data(), in.data() + half, std::complex<T>(0));  // zeros stay zeros: no denormals
  const detail::Plan<T> plan("the 2-D transform", [&] {
    return detail::Fftw<T>::c2r_2d(height, width, in.data(), out.data());
  });
  plan.execute_c2r(in.data(), out.data(), threads);
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    plan.execute_c2r(in.data(), out.data(), threads);
    ms.push_back(1e3 *
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

namespace {

template <typename T>
bool import_one(const std::string& text) {
  return text.empty() || detail::Fftw<T>::import_wisdom(text.c_str()) != 0;
}

template <typename T>
std::string export_one() {
  char* text = detail::Fftw<T>::export_wisdom();
  if (!text) return {};
  std::string out(text);
  std::free(text);  // FFTW's export allocates with malloc
  return out;
}

}  // namespace

bool import_fftw_wisdom(const FftwWisdom& wisdom) {
  detail::fftw_setup();
  const std::lock_guard lock(detail::fftw_planner_mutex());
  const bool single = import_one<float>(wisdom.single_precision);
  const bool twice = import_one<double>(wisdom.double_precision);
  return single && twice;
}

FftwWisdom export_fftw_wisdom() {
  detail::fftw_setup();
  const std::lock_guard lock(detail::fftw_planner_mutex());
  return {export_one<float>(), export_one<double>()};
}

FftwPlanCounts fftw_plan_counts() {
  return {detail::plans_from_wisdom.load(), detail::plans_measured.load(),
          detail::plans_estimated.load()};
}

double inverse_fft_2d_ms(int width, int height, Precision precision, int threads, int repeats) {
  if (width < 1 || height < 1) throw UsageError("the 2-D transform's size must be at least 1x1");
  if (repeats < 1) throw UsageError("the 2-D transform needs at least one run to time");
  const double bytes = precision == Precision::single ? 4.0 : 8.0;
  require_memory(bytes * (2.0 * (width / 2 + 1) * height + static_cast<double>(width) * height), 0,
                 "the " + std::to_string(width) + "x" + std::to_string(height) + " 2-D transform");
  return precision == Precision::single ? time_c2r<float>(width, height, threads, repeats)
                                        : time_c2r<double>(width, height, threads, repeats);
}

}  // namespace fvr
