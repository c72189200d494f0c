// Thin typed wrappers over FFTW's float and double interfaces (internal).
#pragma once

#include <fftw3.h>

#include <sys/mman.h>

#include <complex>
#include <cstdlib>
#include <mutex>
#include <new>

namespace fvr::detail {

// FFTW's planner is not thread-safe; every plan is made and destroyed under this lock.
std::mutex& fftw_planner_mutex();
void fftw_init_threads_once();

template <typename T>
struct Fftw;

template <>
struct Fftw<float> {
  using plan = fftwf_plan;
  static void* malloc(std::size_t n) { return fftwf_malloc(n); }
  static void free(void* p) { fftwf_free(p); }
  static void plan_with_nthreads(int t) { fftwf_plan_with_nthreads(t); }
  static plan r2c_3d_inplace(const int n[3], const int embed_real[3], const int embed_cplx[3],
                             float* in, std::complex<float>* out) {
    return fftwf_plan_many_dft_r2c(3, n, 1, in, embed_real, 1, 0,
                                   reinterpret_cast<fftwf_complex*>(out), embed_cplx, 1, 0,
                                   FFTW_ESTIMATE);
  }
  static plan c2r_2d(int n0, int n1, std::complex<float>* in, float* out) {
    return fftwf_plan_dft_c2r_2d(n0, n1, reinterpret_cast<fftwf_complex*>(in), out, FFTW_ESTIMATE);
  }
  static plan dht(int rank, const int* n, const int* embed, float* data, int nthreads_unused = 0) {
    (void)nthreads_unused;
    const fftwf_r2r_kind kinds[3] = {FFTW_DHT, FFTW_DHT, FFTW_DHT};
    return fftwf_plan_many_r2r(rank, n, 1, data, embed, 1, 0, data, embed, 1, 0, kinds,
                               FFTW_ESTIMATE);
  }
  static plan dht_2d(int n0, int n1, float* in, float* out) {
    return fftwf_plan_r2r_2d(n0, n1, in, out, FFTW_DHT, FFTW_DHT, FFTW_ESTIMATE);
  }
  static void execute_r2r(plan p, float* in, float* out) { fftwf_execute_r2r(p, in, out); }
  static void execute(plan p) { fftwf_execute(p); }
  static void execute_c2r(plan p, std::complex<float>* in, float* out) {
    fftwf_execute_dft_c2r(p, reinterpret_cast<fftwf_complex*>(in), out);
  }
  static void destroy(plan p) { fftwf_destroy_plan(p); }
};

template <>
struct Fftw<double> {
  using plan = fftw_plan;
  static void* malloc(std::size_t n) { return fftw_malloc(n); }
  static void free(void* p) { fftw_free(p); }
  static void plan_with_nthreads(int t) { fftw_plan_with_nthreads(t); }
  static plan r2c_3d_inplace(const int n[3], const int embed_real[3], const int embed_cplx[3],
                             double* in, std::complex<double>* out) {
    return fftw_plan_many_dft_r2c(3, n, 1, in, embed_real, 1, 0,
                                  reinterpret_cast<fftw_complex*>(out), embed_cplx, 1, 0,
                                  FFTW_ESTIMATE);
  }
  static plan c2r_2d(int n0, int n1, std::complex<double>* in, double* out) {
    return fftw_plan_dft_c2r_2d(n0, n1, reinterpret_cast<fftw_complex*>(in), out, FFTW_ESTIMATE);
  }
  static plan dht(int rank, const int* n, const int* embed, double* data, int nthreads_unused = 0) {
    (void)nthreads_unused;
    const fftw_r2r_kind kinds[3] = {FFTW_DHT, FFTW_DHT, FFTW_DHT};
    return fftw_plan_many_r2r(rank, n, 1, data, embed, 1, 0, data, embed, 1, 0, kinds,
                              FFTW_ESTIMATE);
  }
  static plan dht_2d(int n0, int n1, double* in, double* out) {
    return fftw_plan_r2r_2d(n0, n1, in, out, FFTW_DHT, FFTW_DHT, FFTW_ESTIMATE);
  }
  static void execute_r2r(plan p, double* in, double* out) { fftw_execute_r2r(p, in, out); }
  static void execute(plan p) { fftw_execute(p); }
  static void execute_c2r(plan p, std::complex<double>* in, double* out) {
    fftw_execute_dft_c2r(p, reinterpret_cast<fftw_complex*>(in), out);
  }
  static void destroy(plan p) { fftw_destroy_plan(p); }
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
  static constexpr std::size_t kPage = 2u << 20;
  HugeArray() = default;
  explicit HugeArray(std::size_t n) : n_(n) {
    const std::size_t bytes = (n * sizeof(T) + kPage - 1) / kPage * kPage;
    p_ = static_cast<T*>(std::aligned_alloc(kPage, bytes));
    if (!p_) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p_, bytes, MADV_HUGEPAGE);
#endif
  }
  ~HugeArray() {
    std::free(p_);
  }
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
  T* data() const {
    return p_;
  }
  std::size_t size() const {
    return n_;
  }
  T& operator[](std::size_t i) const {
    return p_[i];
  }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace fvr::detail
