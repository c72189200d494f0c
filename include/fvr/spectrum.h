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

#include "fvr/fftw.h"
#include "fvr/filter.h"
#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/projection.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

namespace detail {
struct SpectrumAccess;  // the library's own view of a spectrum's grid (its tests' probes)
}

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
