// The plan's resolution of the options: the only place options become settings, a kernel and
// a thread count.
#include "resample/transform_plan.h"

#include "fvr/threads.h"

namespace fvr::detail {

TransformPlan::TransformPlan(const VolumeGeometry& g, const SpectrumOptions& options)
    : geometry(g),
      kernel(resolve_kernel(options, settings)),
      threads(options.threads > 0 ? options.threads : hardware_threads()),
      memory_limit(options.memory_limit),
      premultiply(options.premultiply),
      tolerance_asked(detail::tolerance_asked(options)),
      tolerance(quadrature_tolerance(options)) {}

Kernel resolve_kernel(const SpectrumOptions& options, Settings& settings) {
  settings = choose_settings(options);
  if (options.custom_kernel) {
    settings.kernel = options.custom_kernel->type();
    settings.width = options.custom_kernel->width();
    return *options.custom_kernel;
  }
  return Kernel(settings.kernel, settings.width, settings.oversampling);
}

bool explicit_settings(const SpectrumOptions& options) {
  return options.kernel || options.kernel_width > 0 || options.oversampling != 0 ||
         options.custom_kernel || options.period != 0 || !options.premultiply;
}

double quadrature_tolerance(const SpectrumOptions& options) {
  if (options.tolerance > 0) return options.tolerance;
  if (tolerance_asked(options)) return 1e-3;
  return options.precision == Precision::double_ ? 1e-10 : 1e-6;
}

}  // namespace fvr::detail
