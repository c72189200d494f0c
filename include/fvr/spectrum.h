// Spectrum: the volume padded, premultiplied and transformed once; every view is a slice of it.
//
// Like a NUFFT plan: the constructor does the O(N^3 log N) work (zero-padding by the
// oversampling factor, division by the kernel's spatial response, 3-D real-to-complex FFT,
// half spectrum kept); project() is const and thread-safe, resampling the central plane
// perpendicular to the view with the kernel and inverse transforming it in 2-D.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fvr/filter.h"
#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

namespace detail {
struct SpectrumAccess;  // the library's own view of a spectrum's grid (its tests' probes)
}

enum class Precision { single, double_ };
std::string to_string(Precision p);  // "float", "double"

// The transform the spectrum is kept in: the complex Fourier half spectrum, or the real
// Hartley transform of the paper's section 5.1 (same memory, about twice the resampling work).
enum class Transform { fourier, hartley };
std::string to_string(Transform t);  // "fourier", "hartley"

// How a view integrates its slice (docs/math.md). `gauss` (the default): Gauss-Legendre nodes
// over the slice's region with counts derived from the tolerance and the view's geometry, the
// image formed by a non-uniform transform: exact to the tolerance whatever the volume holds, at
// a cost that depends on the geometry alone, one linear map. `lattice` (the paper's rule): the
// samples k / (L ps) of a 2-D transform of the fixed period L (Settings::period), exact on
// band-limited volumes with fewer nodes, but bounding no error where the spectrum is cut at
// the slice region's edge (real volumes).
enum class Quadrature { lattice, gauss };
std::string to_string(Quadrature q);  // "lattice", "gauss"

// The numerical settings of a spectrum, fully resolved; a default Settings is what
// choose_settings makes of default options.
struct Settings {
  KernelType kernel = KernelType::kaiser_bessel;
  int width = 5;
  double oversampling = 1.5;  // padded size / volume size, per axis (at least)
  Precision precision = Precision::single;
  Transform transform = Transform::fourier;
  Quadrature quadrature = Quadrature::gauss;
  // The lattice's period of the views' 2-D transforms, in units of the volume's largest side
  // (at least 2: the paper's twice-dense slice). Longer keeps more of the projection's tails
  // off the image (docs/math.md, "The lattice"); the cost per view grows with its square.
  double period = 2;
};

// What a caller asks for. With `tolerance` > 0 the kernel, width, oversampling and precision
// are chosen to meet it (relative max error on band-limited volumes); fields set explicitly
// override that choice.
struct SpectrumOptions {
  std::optional<KernelType> kernel;
  int kernel_width = 0;     // 0: the kernel's default
  double oversampling = 0;  // 0: the kernel's default
  std::optional<Precision> precision;
  double period = 0;  // the lattice's (Settings::period); 0: 2
  Transform transform = Transform::fourier;
  std::optional<Quadrature> quadrature;  // unset: gauss
  double tolerance = 0;
  // A kernel made elsewhere (a designed filter read from a file) instead of kernel/width.
  std::optional<Kernel> custom_kernel;
  // Divide by the kernel's spatial response before transforming (paper section 5). Off only to
  // measure what premultiplication buys (fvr filter report).
  bool premultiply = true;
  int threads = 0;               // 0: all hardware threads
  std::size_t memory_limit = 0;  // bytes; 0: the memory available now
  // The 3-D transform's FFTW plan: from the wisdom FFTW holds for the size (import_fftw_wisdom)
  // if there is any, else estimated (milliseconds); with `measure_plans`, measured where no
  // wisdom is held (FFTW_MEASURE: seconds, a quarter of a minute at 256^3, once per size and
  // precision; the transform up to three times faster) and the wisdom kept for export.
  bool measure_plans = false;
  // Called with a stage name ("premultiply", "transform") and the fraction done.
  std::function<void(const std::string& stage, double fraction)> progress;
};

// FFTW's wisdom, the plans it has measured, as its own text (one per precision): what a
// caller keeps between runs (fvr's command line in its cache folder). Import returns false
// when a text is not wisdom (nothing of it imported); export gives all wisdom held now.
struct FftwWisdom {
  std::string single_precision, double_precision;
};
bool import_fftw_wisdom(const FftwWisdom& wisdom);
FftwWisdom export_fftw_wisdom();
// How the 3-D transforms of this process were planned so far: counts of plans made from
// wisdom, measured, and estimated.
struct FftwPlanCounts {
  int from_wisdom = 0, measured = 0, estimated = 0;
};
FftwPlanCounts fftw_plan_counts();

// Resolves options to settings (the accuracy table lives in accuracy.cpp).
Settings choose_settings(const SpectrumOptions& options);

// Smallest size >= n of the form 2^a 3^b 5^c that is even.
std::int64_t fft_size(std::int64_t n);

// The yardstick of a view's cost: FFTW's complex-to-real transform of a width x height image
// (a view's last step, planned as a view plans it) in this precision on `threads` threads (0:
// all), the median of `repeats` runs after one to warm up, in milliseconds. Throws
// fvr::UsageError for a size or count below 1 and fvr::Error when the arrays do not fit.
double inverse_fft_2d_ms(int width, int height, Precision precision, int threads, int repeats);

class Spectrum {
 public:
  // Throws fvr::Error for an unusable volume (see validate()), NaN or infinite voxels (naming
  // how many), or a spectrum larger than the memory limit (before allocating it).
  explicit Spectrum(const Volume& volume, const SpectrumOptions& options = {});
  // The same from voxels held elsewhere, read in place (float or double), never copied.
  explicit Spectrum(const VolumeView& voxels, const SpectrumOptions& options = {});
  ~Spectrum();
  Spectrum(Spectrum&&) noexcept;
  Spectrum& operator=(Spectrum&&) noexcept;

  // Renders a view, optionally filtered or at a coarser refinement level. Thread-safe. Throws
  // fvr::UsageError for a view of size 0 and fvr::Error when the image buffers would not fit in
  // memory.
  Image project(const View& view, const ProjectOptions& options = {},
                ProjectStats* stats = nullptr) const;

  // Renders many views (orbits, batches), each with all threads in turn, which measured
  // faster than one view per thread; `sink` receives each image as it is done.
  void project(const std::vector<View>& views,
               const std::function<void(std::size_t index, Image&& image)>& sink,
               const ProjectOptions& options = {}) const;
  std::vector<Image> project(const std::vector<View>& views) const;

  // The continuous Fourier transform of the band-limited volume at world frequency eta
  // (cycles per world unit): integral f(x) exp(-2 pi i eta.x) dx, zero outside the Nyquist box.
  std::complex<double> transform(Vec3 eta) const;

  const VolumeGeometry& geometry() const;
  const Settings& settings() const;
  const Kernel& kernel() const;
  std::array<std::int64_t, 3> padded_size() const;
  std::size_t bytes() const;  // memory held by the spectrum
  int threads() const;

  // Bytes a spectrum of a volume of this size would hold, with these settings.
  static double estimate_bytes(std::array<std::int64_t, 3> size, const Settings& settings);

  struct Impl;

 private:
  friend struct detail::SpectrumAccess;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fvr
