// Thin typed wrappers over FFTW's float and double interfaces, and the plan every FFTW user
// holds (internal).
#pragma once

#include <fftw3.h>

#include <complex>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>
#include <string>
#include <utility>

#include "fvr/error.h"
#include "fvr/memory.h"

namespace fvr::detail {

// Prepares FFTW once per process: its planner made thread-safe, its parallel loops run on fvr's
// thread pool (FFTW starts no threads of its own), every plan made for hardware_threads()
// threads. Plan calls it before planning.
void fftw_setup();

// Held around every FFTW planner call, plan destruction and wisdom import or export: FFTW's own
// planner lock (fftw_make_planner_thread_safe) does not cover the wisdom functions.
std::mutex& fftw_planner_mutex();

// Parallel loops FFTW has handed to fvr's pool so far (a diagnostic).
std::uint64_t fftw_parallel_loops();

// While alive, FFTW plans this thread executes run their parallel loops on at most `threads`
// threads (0: hardware_threads()).
class FftwThreads {
 public:
  explicit FftwThreads(int threads);
  ~FftwThreads();
  FftwThreads(const FftwThreads&) = delete;
  FftwThreads& operator=(const FftwThreads&) = delete;

 private:
  int saved_;
};

template <typename T>
struct Fftw;

template <>
struct Fftw<float> {
  using plan = fftwf_plan;
  static void* malloc(std::size_t n) { return fftwf_malloc(n); }
  static void free(void* p) { fftwf_free(p); }
  static plan r2c_3d_inplace(const int n[3], const int embed_real[3], const int embed_cplx[3],
                             float* in, std::complex<float>* out, unsigned flags = FFTW_ESTIMATE) {
    return fftwf_plan_many_dft_r2c(3, n, 1, in, embed_real, 1, 0,
                                   reinterpret_cast<fftwf_complex*>(out), embed_cplx, 1, 0, flags);
  }
  static int import_wisdom(const char* text) { return fftwf_import_wisdom_from_string(text); }
  static char* export_wisdom() { return fftwf_export_wisdom_to_string(); }
  static plan c2r_3d_inplace(const int n[3], const int embed_cplx[3], const int embed_real[3],
                             std::complex<float>* in, float* out) {
    return fftwf_plan_many_dft_c2r(3, n, 1, reinterpret_cast<fftwf_complex*>(in), embed_cplx, 1, 0,
                                   out, embed_real, 1, 0, FFTW_ESTIMATE);
  }
  static plan r2c_1d(int n, float* in, std::complex<float>* out) {
    return fftwf_plan_dft_r2c_1d(n, in, reinterpret_cast<fftwf_complex*>(out), FFTW_ESTIMATE);
  }
  static plan c2c_2d_backward(int n0, int n1, std::complex<float>* data) {
    auto* d = reinterpret_cast<fftwf_complex*>(data);
    return fftwf_plan_dft_2d(n0, n1, d, d, FFTW_BACKWARD, FFTW_ESTIMATE);
  }
  static plan r2c_2d(int n0, int n1, float* in, std::complex<float>* out) {
    return fftwf_plan_dft_r2c_2d(n0, n1, in, reinterpret_cast<fftwf_complex*>(out), FFTW_ESTIMATE);
  }
  static void execute_r2c(plan p, float* in, std::complex<float>* out) {
    fftwf_execute_dft_r2c(p, in, reinterpret_cast<fftwf_complex*>(out));
  }
  static plan c2r_2d(int n0, int n1, std::complex<float>* in, float* out) {
    return fftwf_plan_dft_c2r_2d(n0, n1, reinterpret_cast<fftwf_complex*>(in), out, FFTW_ESTIMATE);
  }
  static plan dht(int rank, const int* n, const int* embed, float* data) {
    const fftwf_r2r_kind kinds[3] = {FFTW_DHT, FFTW_DHT, FFTW_DHT};
    return fftwf_plan_many_r2r(rank, n, 1, data, embed, 1, 0, data, embed, 1, 0, kinds,
                               FFTW_ESTIMATE);
  }
  static void execute(plan p) { fftwf_execute(p); }
  static void execute_c2r(plan p, std::complex<float>* in, float* out) {
    fftwf_execute_dft_c2r(p, reinterpret_cast<fftwf_complex*>(in), out);
  }
  static void execute_dft(plan p, std::complex<float>* in, std::complex<float>* out) {
    fftwf_execute_dft(p, reinterpret_cast<fftwf_complex*>(in),
                      reinterpret_cast<fftwf_complex*>(out));
  }
  static void destroy(plan p) { fftwf_destroy_plan(p); }
};

template <>
struct Fftw<double> {
  using plan = fftw_plan;
  static void* malloc(std::size_t n) { return fftw_malloc(n); }
  static void free(void* p) { fftw_free(p); }
  static plan r2c_3d_inplace(const int n[3], const int embed_real[3], const int embed_cplx[3],
                             double* in, std::complex<double>* out,
                             unsigned flags = FFTW_ESTIMATE) {
    return fftw_plan_many_dft_r2c(3, n, 1, in, embed_real, 1, 0,
                                  reinterpret_cast<fftw_complex*>(out), embed_cplx, 1, 0, flags);
  }
  static int import_wisdom(const char* text) { return fftw_import_wisdom_from_string(text); }
  static char* export_wisdom() { return fftw_export_wisdom_to_string(); }
  static plan c2r_3d_inplace(const int n[3], const int embed_cplx[3], const int embed_real[3],
                             std::complex<double>* in, double* out) {
    return fftw_plan_many_dft_c2r(3, n, 1, reinterpret_cast<fftw_complex*>(in), embed_cplx, 1, 0,
                                  out, embed_real, 1, 0, FFTW_ESTIMATE);
  }
  static plan r2c_1d(int n, double* in, std::complex<double>* out) {
    return fftw_plan_dft_r2c_1d(n, in, reinterpret_cast<fftw_complex*>(out), FFTW_ESTIMATE);
  }
  static plan c2c_2d_backward(int n0, int n1, std::complex<double>* data) {
    auto* d = reinterpret_cast<fftw_complex*>(data);
    return fftw_plan_dft_2d(n0, n1, d, d, FFTW_BACKWARD, FFTW_ESTIMATE);
  }
  static plan r2c_2d(int n0, int n1, double* in, std::complex<double>* out) {
    return fftw_plan_dft_r2c_2d(n0, n1, in, reinterpret_cast<fftw_complex*>(out), FFTW_ESTIMATE);
  }
  static void execute_r2c(plan p, double* in, std::complex<double>* out) {
    fftw_execute_dft_r2c(p, in, reinterpret_cast<fftw_complex*>(out));
  }
  static plan c2r_2d(int n0, int n1, std::complex<double>* in, double* out) {
    return fftw_plan_dft_c2r_2d(n0, n1, reinterpret_cast<fftw_complex*>(in), out, FFTW_ESTIMATE);
  }
  static plan dht(int rank, const int* n, const int* embed, double* data) {
    const fftw_r2r_kind kinds[3] = {FFTW_DHT, FFTW_DHT, FFTW_DHT};
    return fftw_plan_many_r2r(rank, n, 1, data, embed, 1, 0, data, embed, 1, 0, kinds,
                              FFTW_ESTIMATE);
  }
  static void execute(plan p) { fftw_execute(p); }
  static void execute_c2r(plan p, std::complex<double>* in, double* out) {
    fftw_execute_dft_c2r(p, reinterpret_cast<fftw_complex*>(in), out);
  }
  static void execute_dft(plan p, std::complex<double>* in, std::complex<double>* out) {
    fftw_execute_dft(p, reinterpret_cast<fftw_complex*>(in), reinterpret_cast<fftw_complex*>(out));
  }
  static void destroy(plan p) { fftw_destroy_plan(p); }
};

// How the plans of plan_measured were made (fftw_plan_counts).
enum class PlanSource { wisdom, measured, estimated };
void count_plan(PlanSource source);

// A plan made from the wisdom FFTW holds for the problem if any (FFTW_WISDOM_ONLY), else by
// measurement when `measure` (FFTW_MEASURE: it overwrites the arrays, so plan before filling
// them) or estimated. `planner(flags)` returns the raw plan.
template <typename T, typename Planner>
typename Fftw<T>::plan plan_measured(bool measure, Planner&& planner) {
  if (auto p = planner(FFTW_WISDOM_ONLY | FFTW_MEASURE)) {
    count_plan(PlanSource::wisdom);
    return p;
  }
  count_plan(measure ? PlanSource::measured : PlanSource::estimated);
  return planner(measure ? FFTW_MEASURE : FFTW_ESTIMATE);
}

// An FFTW plan, owned: made by a planner call (after fftw_setup), destroyed with the object,
// move-only. FFTW's planner is thread-safe after fftw_setup and its execute calls are too, so
// one plan may run on several threads at once (the new-array calls on arrays of its own).
template <typename T>
class Plan {
 public:
  using Raw = typename Fftw<T>::plan;

  Plan() = default;
  // Runs `planner` (returning a plan, or null when FFTW cannot make it); throws fvr::Error
  // naming `what` on null.
  template <typename Planner>
  Plan(const char* what, Planner&& planner) {
    fftw_setup();
    {
      const std::lock_guard lock(fftw_planner_mutex());
      p_ = std::forward<Planner>(planner)();
    }
    if (!p_) throw Error(std::string("FFTW could not plan ") + what);
  }
  ~Plan() { reset(); }
  Plan(Plan&& o) noexcept : p_(std::exchange(o.p_, nullptr)) {}
  Plan& operator=(Plan&& o) noexcept {
    if (this != &o) {
      reset();
      p_ = std::exchange(o.p_, nullptr);
    }
    return *this;
  }
  Plan(const Plan&) = delete;
  Plan& operator=(const Plan&) = delete;

  Raw get() const { return p_; }
  explicit operator bool() const { return p_ != nullptr; }

  // Executes on the arrays it was planned for, or on new ones of the same layout and alignment,
  // on up to `threads` threads (0: all).
  void execute(int threads) const {
    const FftwThreads t(threads);
    Fftw<T>::execute(p_);
  }
  void execute_c2r(std::complex<T>* in, T* out, int threads) const {
    const FftwThreads t(threads);
    Fftw<T>::execute_c2r(p_, in, out);
  }
  void execute_r2c(T* in, std::complex<T>* out, int threads) const {
    const FftwThreads t(threads);
    Fftw<T>::execute_r2c(p_, in, out);
  }
  void execute_dft(std::complex<T>* in, std::complex<T>* out, int threads) const {
    const FftwThreads t(threads);
    Fftw<T>::execute_dft(p_, in, out);
  }

 private:
  void reset() {
    if (p_) {
      const std::lock_guard lock(fftw_planner_mutex());
      Fftw<T>::destroy(p_);
    }
    p_ = nullptr;
  }
  Raw p_ = nullptr;
};

template <typename T>
struct RealOf {
  using type = T;
};
template <typename T>
struct RealOf<std::complex<T>> {
  using type = T;
};

// An FFTW-allocated array (aligned for SIMD), freed on destruction.
template <typename T>
class FftwArray {
 public:
  FftwArray() = default;
  explicit FftwArray(std::size_t n) : n_(n) {
    p_ = static_cast<T*>(Fftw<typename RealOf<T>::type>::malloc(n * sizeof(T)));
    if (!p_) throw std::bad_alloc();
  }
  ~FftwArray() { reset(); }
  FftwArray(FftwArray&& o) noexcept : p_(o.p_), n_(o.n_) {
    o.p_ = nullptr;
    o.n_ = 0;
  }
  FftwArray& operator=(FftwArray&& o) noexcept {
    if (this != &o) {
      reset();
      p_ = o.p_;
      n_ = o.n_;
      o.p_ = nullptr;
      o.n_ = 0;
    }
    return *this;
  }
  T* data() const { return p_; }
  std::size_t size() const { return n_; }
  T& operator[](std::size_t i) const { return p_[i]; }
  void reset() {
    if (p_) Fftw<typename RealOf<T>::type>::free(p_);
    p_ = nullptr;
    n_ = 0;
  }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

// A large array on 2 MiB-aligned memory advised to use transparent huge pages: the spectrum,
// whose kernel taps jump between planes, would otherwise miss the TLB on most of them.
template <typename T>
class HugeArray {
 public:
  HugeArray() = default;
  explicit HugeArray(std::size_t n)
      : p_(static_cast<T*>(allocate_huge_pages(n * sizeof(T)))), n_(n) {}
  ~HugeArray() { std::free(p_); }
  HugeArray(HugeArray&& o) noexcept : p_(o.p_), n_(o.n_) {
    o.p_ = nullptr;
    o.n_ = 0;
  }
  HugeArray& operator=(HugeArray&& o) noexcept {
    if (this != &o) {
      std::free(p_);
      p_ = o.p_;
      n_ = o.n_;
      o.p_ = nullptr;
      o.n_ = 0;
    }
    return *this;
  }
  T* data() const { return p_; }
  std::size_t size() const { return n_; }
  T& operator[](std::size_t i) const { return p_[i]; }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace fvr::detail
