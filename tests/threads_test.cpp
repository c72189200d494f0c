// The thread pool and FFTW on it: the default thread count follows the affinity mask,
// exceptions reach the caller, nested and concurrent callers get correct results, and FFTW's
// parallel loops run on the pool instead of threads of its own.
#include <gtest/gtest.h>

#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/util/fft.h"
#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"

using namespace fvr;

namespace {

// CPUs in this process's affinity mask, read here independently of the library.
std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

// Threads of this process now.
int process_threads() {
  int count = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/task"))
    ++count;
  return count;
}

// Pins the process to the given CPUs, then reports what the library makes of it on stderr:
// the default thread count, how many threads a default parallel_for used, a default
// spectrum's threads and FFTW's planner thread count. Runs in a child process.
[[noreturn]] void report_under_mask(const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c : cpus) CPU_SET(c, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    std::fprintf(stderr, "sched_setaffinity failed\n");
    std::_Exit(2);
  }
  std::mutex m;
  std::set<std::thread::id> ids;
  parallel_for(64, 0, [&](std::int64_t, std::int64_t) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::lock_guard lock(m);
    ids.insert(std::this_thread::get_id());
  });
  const Spectrum spectrum(blob_phantom(32));
  std::fprintf(stderr, "default %d, used %zu, spectrum %d, fftw %d\n", hardware_threads(),
               ids.size(), spectrum.threads(), fftwf_planner_nthreads());
  std::_Exit(0);
}

// Forward 3-D DFT of the plane wave exp(2 pi i f.x / n) on an n^3 grid with `threads`: the
// largest deviation from its closed form (n^3 at frequency f, zero elsewhere) relative to n^3.
double plane_wave_error(int n, int threads, std::array<int, 3> f) {
  const std::size_t count = static_cast<std::size_t>(n) * n * n;
  detail::FftwArray<std::complex<double>> in(count), out(count);
  const detail::Plan<double> plan("a test transform", [&] {
    return fftw_plan_dft_3d(n, n, n, reinterpret_cast<fftw_complex*>(in.data()),
                            reinterpret_cast<fftw_complex*>(out.data()), FFTW_FORWARD,
                            FFTW_ESTIMATE);
  });
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double phase = 2 * std::numbers::pi * (f[0] * x + f[1] * y + f[2] * z) / n;
        in[(static_cast<std::size_t>(z) * n + y) * n + x] = std::polar(1.0, phase);
      }
  plan.execute(threads);
  double worst = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const bool peak = x == f[0] && y == f[1] && z == f[2];
        const std::complex<double> truth = peak ? static_cast<double>(count) : 0.0;
        worst =
            std::max(worst, std::abs(out[(static_cast<std::size_t>(z) * n + y) * n + x] - truth));
      }
  return worst / static_cast<double>(count);
}

// Sum of i^2 over [0, n).
std::int64_t sum_of_squares(std::int64_t n) {
  return (n - 1) * n * (2 * n - 1) / 6;
}

}  // namespace

TEST(Threads, DefaultCountIsTheAffinityMask) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::vector<int> cpus = allowed_cpus();
  ASSERT_FALSE(cpus.empty());
  EXPECT_EQ(hardware_threads(), static_cast<int>(cpus.size()));
  // One CPU (as under taskset -c): one thread everywhere, in a fresh process
  EXPECT_EXIT(report_under_mask({cpus[0]}), testing::ExitedWithCode(0),
              "default 1, used 1, spectrum 1, fftw 1\n");
  if (cpus.size() >= 2) {
    EXPECT_EXIT(report_under_mask({cpus[0], cpus[1]}), testing::ExitedWithCode(0),
                "default 2, used [12], spectrum 2, fftw 2\n");
  }
}

TEST(Threads, ExceptionsReachTheCaller) {
  // Thrown on a thread other than the caller's, by type and message
  const auto caller = std::this_thread::get_id();
  for (int round = 0; round < 20; ++round) {
    std::atomic<bool> other_threw{false};
    try {
      parallel_for(1000, 2, [&](std::int64_t b, std::int64_t) {
        if (std::this_thread::get_id() != caller) {
          other_threw = true;
          throw UsageError("chunk at " + std::to_string(b));
        }
        // The caller waits for another thread to take a chunk (at most 10 s)
        const auto t0 = std::chrono::steady_clock::now();
        while (!other_threw && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
          std::this_thread::yield();
      });
      ADD_FAILURE() << "no exception reached the caller";
    } catch (const UsageError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("chunk at ", 0), 0u) << e.what();
    }
    EXPECT_TRUE(other_threw);
  }
  // Thrown by one chunk of many on all threads; the first is rethrown, the rest stop
  std::atomic<int> calls{0};
  EXPECT_THROW(parallel_for(100000, 0,
                            [&](std::int64_t b, std::int64_t e) {
                              ++calls;
                              if (b <= 500 && 500 < e) throw std::runtime_error("at 500");
                            }),
               std::runtime_error);
  // The pool still works afterwards
  for (std::int64_t n : {1, 7, 1000, 123457}) {
    std::atomic<std::int64_t> sum{0};
    parallel_for(n, 0, [&](std::int64_t b, std::int64_t e) {
      std::int64_t s = 0;
      for (std::int64_t i = b; i < e; ++i) s += i * i;
      sum += s;
    });
    EXPECT_EQ(sum.load(), sum_of_squares(n)) << n;
  }
}

TEST(Threads, NestedCallersComplete) {
  // A loop inside a loop's body: every inner sum right, run on the thread of its outer chunk
  constexpr int kOuter = 64;
  std::vector<std::int64_t> sums(kOuter, -1);
  std::atomic<int> elsewhere{0};
  parallel_for(kOuter, 0, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      const auto outer = std::this_thread::get_id();
      std::atomic<std::int64_t> sum{0};
      parallel_for(1000 + i, 0, [&](std::int64_t ib, std::int64_t ie) {
        if (std::this_thread::get_id() != outer) ++elsewhere;
        for (std::int64_t k = ib; k < ie; ++k) sum += k * k;
      });
      sums[i] = sum;
    }
  });
  for (int i = 0; i < kOuter; ++i) EXPECT_EQ(sums[i], sum_of_squares(1000 + i)) << i;
  EXPECT_EQ(elsewhere.load(), 0);

  // FFTW inside a loop's body: its parallel loops come back to the pool, which runs them inline
  constexpr int kTransforms = 8;
  std::vector<double> errors(kTransforms, 1);
  parallel_for(kTransforms, 0, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i)
      errors[i] = plane_wave_error(24, 0, {static_cast<int>(i), 3, static_cast<int>(2 * i)});
  });
  for (int i = 0; i < kTransforms; ++i) EXPECT_LE(errors[i], 1e-12) << i;
}

TEST(Threads, ConcurrentCallersGetTheirOwnResults) {
  constexpr int kCallers = 4;
  std::vector<int> wrong(kCallers, 0), misrouted(kCallers, 0);
  std::vector<double> fft_error(kCallers, 0);
  std::vector<std::thread> callers;
  for (int c = 0; c < kCallers; ++c)
    callers.emplace_back([&, c] {
      for (int round = 0; round < 50; ++round) {
        // A sum of its own size
        const std::int64_t n = 5000 + 97 * c + round;
        std::atomic<std::int64_t> sum{0};
        parallel_for(n, 0, [&](std::int64_t b, std::int64_t e) {
          std::int64_t s = 0;
          for (std::int64_t i = b; i < e; ++i) s += i * i;
          sum += s;
        });
        if (sum != sum_of_squares(n)) ++wrong[c];
        // Its own exception
        try {
          parallel_for(n, 0, [&](std::int64_t b, std::int64_t e) {
            if (b <= n / 2 && n / 2 < e) throw Error("caller " + std::to_string(c));
          });
          ++misrouted[c];
        } catch (const Error& e) {
          if (std::string(e.what()) != "caller " + std::to_string(c)) ++misrouted[c];
        }
      }
      // Its own transforms
      for (int round = 0; round < 4; ++round)
        fft_error[c] = std::max(fft_error[c], plane_wave_error(32, 0, {c, round, 5}));
    });
  for (auto& t : callers) t.join();
  for (int c = 0; c < kCallers; ++c) {
    EXPECT_EQ(wrong[c], 0) << "caller " << c;
    EXPECT_EQ(misrouted[c], 0) << "caller " << c;
    EXPECT_LE(fft_error[c], 1e-12) << "caller " << c;
  }
}

TEST(Threads, FftwRunsOnThePool) {
  // The pool exists after one parallel loop; FFTW then adds no threads of its own
  parallel_for(1000, 0, [](std::int64_t, std::int64_t) {});
  const int before = process_threads();
  const std::uint64_t loops = detail::fftw_parallel_loops();
  EXPECT_LE(plane_wave_error(64, 0, {5, 11, 60}), 1e-12);
  const Spectrum spectrum(blob_phantom(48));
  EXPECT_EQ(process_threads(), before);
  if (hardware_threads() > 1) {
    EXPECT_GT(detail::fftw_parallel_loops(), loops) << "FFTW's threaded plans never ran";
  }
  // One thread asked for: FFTW's loops run inline
  EXPECT_LE(plane_wave_error(32, 1, {1, 2, 3}), 1e-12);
  EXPECT_EQ(process_threads(), before);
}

TEST(Threads, NullPlanIsAnError) {
  // FFTW refuses a transform of negative size: a clear fvr::Error, not a crash
  try {
    const detail::Plan<float> plan("a transform of size -4", [] {
      return fftwf_plan_dft_r2c_1d(-4, nullptr, nullptr, FFTW_ESTIMATE);
    });
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "FFTW could not plan a transform of size -4");
  }
}
