// The plan cache: one bounded cache per precision.
#include "util/fft_plans.h"

#include <tuple>

#include "util/bounded_cache.h"
#include "util/instantiate.h"

namespace fvr::detail {

namespace {

using Key = std::tuple<FftKind, int, int>;

// Never destroyed: plans outliving FFTW's planner lock at exit would be destroyed under a lock
// that no longer exists.
template <typename T>
BoundedCache<Key, Plan<T>>& cache() {
  static auto* c = new BoundedCache<Key, Plan<T>>(kFftPlanCapacity);
  return *c;
}

template <typename T>
Plan<T> make_plan(FftKind kind, int n0, int n1) {
  using C = std::complex<T>;
  const std::size_t real = static_cast<std::size_t>(n0) * n1;
  const std::size_t half = static_cast<std::size_t>(kind == FftKind::r2c_1d ? 1 : n0) *
                           (static_cast<std::size_t>(kind == FftKind::r2c_1d ? n0 : n1) / 2 + 1);
  switch (kind) {
    case FftKind::c2r_2d: {
      FftwArray<C> in(half);
      FftwArray<T> out(real);
      return Plan<T>("a 2-D inverse transform",
                     [&] { return Fftw<T>::c2r_2d(n0, n1, in.data(), out.data()); });
    }
    case FftKind::r2c_2d: {
      FftwArray<T> in(real);
      FftwArray<C> out(half);
      return Plan<T>("a 2-D transform",
                     [&] { return Fftw<T>::r2c_2d(n0, n1, in.data(), out.data()); });
    }
    case FftKind::r2c_1d: {
      FftwArray<T> in(real);
      FftwArray<C> out(half);
      return Plan<T>("a row transform", [&] { return Fftw<T>::r2c_1d(n0, in.data(), out.data()); });
    }
    case FftKind::c2c_2d_backward: {
      FftwArray<C> data(real);
      return Plan<T>("a 2-D complex transform",
                     [&] { return Fftw<T>::c2c_2d_backward(n0, n1, data.data()); });
    }
  }
  throw Error("unknown transform kind");
}

}  // namespace

template <typename T>
std::shared_ptr<const Plan<T>> fft_plan(FftKind kind, int n0, int n1) {
  return cache<T>().get(
      {kind, n0, n1}, [&] { return std::make_shared<const Plan<T>>(make_plan<T>(kind, n0, n1)); });
}

std::size_t fft_plans_cached() {
  return cache<float>().size() + cache<double>().size();
}

#define FVR_FFT_PLAN(T) template std::shared_ptr<const Plan<T>> fft_plan<T>(FftKind, int, int);
FVR_FOR_EACH_PRECISION(FVR_FFT_PLAN)
#undef FVR_FFT_PLAN

}  // namespace fvr::detail
