// Choosing kernel, width, padding and precision from a requested accuracy.
//
// The table is measured (tools/accuracy_table, docs/accuracy.md): each row is the cheapest
// setting whose worst relative max error on the band-limited blob volumes stays below `error`.
#include <cmath>

#include "fvr/error.h"
#include "fvr/settings.h"

namespace fvr {

namespace {

struct Row {
  double error;  // worst measured error, rounded up
  int width;
  double oversampling;
  Precision precision;
};

// Kaiser-Bessel settings in order of cost per view (width, then padding), each with 1.5x the
// worst error measured (docs/accuracy.md) over the blob volumes, the white-noise volume with
// non-zero borders and a real MRI. Below 2e-7 the float32 voxels themselves limit accuracy.
constexpr Row kTable[] = {
    {1.2e-2, 3, 2.0, Precision::single}, {2.5e-3, 4, 2.0, Precision::single},
    {7.5e-4, 5, 1.5, Precision::single}, {1.6e-4, 5, 2.0, Precision::single},
    {8.5e-5, 6, 1.5, Precision::single}, {3.7e-5, 6, 2.0, Precision::single},
    {9.6e-6, 7, 1.5, Precision::single}, {2.5e-6, 7, 2.0, Precision::single},
    {1.8e-6, 8, 1.5, Precision::single}, {4.6e-7, 8, 2.0, Precision::double_},
    {2e-7, 10, 2.0, Precision::double_},
};

// The paper's 100% zero padding, except for the wider Kaiser-Bessel kernels, which reach the
// same accuracy with 50% padding and less than half the memory.
double default_oversampling(KernelType type, int width) {
  return type == KernelType::kaiser_bessel && width >= 5 ? 1.5 : 2.0;
}

}  // namespace

Settings choose_settings(const SpectrumOptions& opt) {
  Settings s;
  if (opt.tolerance < 0 || !std::isfinite(opt.tolerance))
    throw OptionError("tolerance", "must be a positive number");
  if (opt.tolerance > 0) {
    // Cheapest Kaiser-Bessel row that meets the tolerance
    const Row* pick = nullptr;
    for (const Row& r : kTable)
      if (r.error <= opt.tolerance) {
        pick = &r;
        break;
      }
    if (!pick)
      throw OptionError("tolerance", "below 2e-7 cannot be met: float32 voxels limit the accuracy");
    s.kernel = KernelType::kaiser_bessel;
    s.width = pick->width;
    s.oversampling = pick->oversampling;
    s.precision = pick->precision;
    if (opt.kernel && *opt.kernel != KernelType::kaiser_bessel)
      throw UsageError("a tolerance chooses the kernel itself; ask for a tolerance or a kernel");
  } else {
    s.kernel = opt.kernel.value_or(KernelType::kaiser_bessel);
    s.width = opt.kernel_width > 0 ? opt.kernel_width : Kernel::default_width(s.kernel);
    s.oversampling = default_oversampling(s.kernel, s.width);
    s.precision = Precision::single;
  }
  if (opt.kernel_width < 0) throw OptionError("kernel_width", "must be positive");
  if (opt.kernel_width > 0) s.width = opt.kernel_width;
  if (opt.oversampling != 0) {
    if (!(opt.oversampling >= 1) || !std::isfinite(opt.oversampling))
      throw OptionError("oversampling", "the padding factor must be at least 1");
    s.oversampling = opt.oversampling;
  }
  if (opt.precision) s.precision = *opt.precision;
  if (opt.period != 0) {
    if (!(opt.period >= 2 && opt.period <= 64))
      throw OptionError("period",
                        "the slice period must be 2 to 64 times the volume's largest side");
    s.period = opt.period;
  }
  s.transform = opt.transform;
  s.quadrature = opt.quadrature.value_or(Quadrature::gauss);
  return s;
}

}  // namespace fvr
