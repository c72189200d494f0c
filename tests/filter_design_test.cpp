// POCS filter design: the constraint residual decreases, the designed 3^3 filter beats
// trilinear interpolation, and the kernel is what the file stores.
#include <gtest/gtest.h>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/filter_design.h"
#include "fvr/spectrum.h"

using namespace fvr;

namespace {
double worst_blob_error(const SpectrumOptions& opt) {
  return cases::worst_blob_error(cases::blob_cases(), opt);
}
}  // namespace

TEST(Pocs, ResidualNeverGrowsAndFalls) {
  for (int w : {3, 4, 6})
    for (double sigma : {1.0, 1.1, 2.0}) {
      const PocsDesign d = design_pocs(w, sigma);
      ASSERT_GT(d.residuals.size(), 2u);
      for (std::size_t i = 1; i < d.residuals.size(); ++i)
        ASSERT_LE(d.residuals[i], d.residuals[i - 1] * (1 + 1e-9)) << "w=" << w << " i=" << i;
      EXPECT_LT(d.residuals.back(), 0.3 * d.residuals.front()) << "w=" << w << " sigma=" << sigma;
    }
}

TEST(Pocs, KernelIsCompactAndConfined) {
  const Kernel k(KernelType::pocs, 3, 2.0);
  EXPECT_EQ(k(1.5 + 1e-9), 0.0);
  EXPECT_GT(k(0), 0.0);
  // Little response where the first copy of the padded cube begins, next to the passband
  EXPECT_LT(std::abs(k.spatial(0.75)), 1e-2 * k.spatial(0));
  EXPECT_GT(k.spatial(0.25), 0.5 * k.spatial(0));
}

TEST(Pocs, Premultiplied3x3x3BeatsTrilinear) {
  SpectrumOptions pocs, trilinear;
  pocs.kernel = KernelType::pocs;
  pocs.kernel_width = 3;
  pocs.oversampling = 2;
  trilinear.kernel = KernelType::trilinear;
  trilinear.oversampling = 2;
  const double e_pocs = worst_blob_error(pocs), e_tri = worst_blob_error(trilinear);
  EXPECT_LT(e_pocs, 0.5 * e_tri);
  EXPECT_LT(e_pocs, 4e-3);  // under one 8-bit grey level
}

TEST(Pocs, FileRoundTripIsTheSameKernel) {
  const PocsDesign d = design_pocs(4, 1.1);
  const Kernel a(KernelType::pocs, 4, 1.1);
  const Kernel b = Kernel::from_cosines(4, 1.1, d.period, d.cosines);
  for (double u = -2; u <= 2; u += 0.05) EXPECT_DOUBLE_EQ(a(u), b(u));
  EXPECT_THROW(design_pocs(1, 2.0), UsageError);
  EXPECT_THROW(design_pocs(4, 0.5), UsageError);
}
