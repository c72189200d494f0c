// The numerical settings of a spectrum: what a caller asks for (SpectrumOptions), what it is
// resolved to (Settings, choose_settings), and the words of both (precision, transform,
// quadrature). The vocabulary below the Spectrum class.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "fvr/kernel.h"

namespace fvr {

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

// Resolves options to settings (the accuracy table lives in accuracy.cpp).
Settings choose_settings(const SpectrumOptions& options);

}  // namespace fvr
