// The plan of fvr's transforms (internal; FINUFFT's plan object): what every forward or adjoint
// transform of one volume carries, resolved from the options once. The spectrum, the projector,
// the back-projection, the tilt series and the distributed spectrum each hold one beside their
// grid and pass it whole to the view paths, which take a view's geometry and options as the
// only other values.
#pragma once

#include <cstddef>

#include "fvr/kernel.h"
#include "fvr/settings.h"
#include "fvr/volume.h"

namespace fvr::detail {

struct TransformPlan {
  // Resolves the options (choose_settings, the kernel, the threads, the tolerance); throws
  // fvr::UsageError for options that contradict each other.
  TransformPlan(const VolumeGeometry& geometry, const SpectrumOptions& options);

  VolumeGeometry geometry;  // the volume's, or the grid a back-projection fills
  Settings settings;
  Kernel kernel;             // the resampling kernel (its taps come from it)
  int threads;               // resolved: at least 1
  std::size_t memory_limit;  // bytes; 0: the memory available at each request
  bool premultiply;
  // Whether a tolerance was asked (one given, or the default's): the lattice bounds none
  bool tolerance_asked;
  // The tolerance the Gauss rule integrates each view to
  double tolerance;

  bool single() const { return settings.precision == Precision::single; }
  // The memory limit of a request that may set its own (0: the plan's)
  std::size_t limit(std::size_t asked) const { return asked ? asked : memory_limit; }
};

// The settings and kernel of spectrum options: choose_settings, or the custom kernel's.
Kernel resolve_kernel(const SpectrumOptions& options, Settings& settings);

// Options that set the kernel, padding, period or premultiplication themselves rather than
// through a tolerance.
bool explicit_settings(const SpectrumOptions& options);
// Whether the options ask for a tolerance: one given, or the default's (not explicit settings).
inline bool tolerance_asked(const SpectrumOptions& options) {
  return options.tolerance > 0 || !explicit_settings(options);
}
// The tolerance the views of these options integrate to: the one asked for, else the default's
// 1e-3; explicit kernel settings leave the kernel's error alone, the rule keeping well below it.
double quadrature_tolerance(const SpectrumOptions& options);

}  // namespace fvr::detail
