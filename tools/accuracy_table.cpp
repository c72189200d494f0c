// Measures the error of every kernel, width and padding on the band-limited blob volumes and
// prints docs/accuracy.md's table. Rerun: build/accuracy_table > docs/accuracy.md
#include <cstdio>
#include <cstring>
#include <string>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/raysum.h"
#include "fvr/spectrum.h"
#ifdef FVR_HAVE_IO
#include "fvr/io/volume_io.h"
#endif

using namespace fvr;

namespace {

double noise_error(const cases::NoiseCase& c, const SpectrumOptions& opt) {
  const Spectrum spectrum(c.volume, opt);
  double worst = 0;
  for (std::size_t i = 0; i < c.views.size(); ++i)
    worst = std::max(worst, cases::relative_error(spectrum.project(c.views[i]), c.truth[i]));
  return worst;
}

// Axis views with square pixels of a real volume against exact voxel sums.
double real_error(const Volume& v, const SpectrumOptions& opt) {
  if (v.data.empty()) return -1;
  const Spectrum spectrum(v, opt);
  double worst = 0;
  for (int axis = 0; axis < 3; ++axis)
    if (cases::axis_has_square_pixels(v, axis)) {
      const View view = cases::axis_view(v, axis);
      worst = std::max(
          worst, cases::relative_error(spectrum.project(view), cases::voxel_sums(v, view, axis)));
    }
  return worst;
}

std::string cell(double e) {
  if (e < 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.2e", e);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string data = FVR_SHARED_DATA;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    if (std::strcmp(argv[i], "--data") == 0 && i + 1 < argc) data = argv[++i];
  }
  Volume real;
  const std::string real_name = "stroke_T1.nii.gz";
#ifdef FVR_HAVE_IO
  try {
    real = io::read_volume(data + "/" + real_name, available_memory());
  } catch (const Error& e) {
    std::fprintf(stderr, "no real volume (%s): that column is left empty\n", e.what());
  }
#endif
  const auto cs = cases::blob_cases();
  const auto noise = cases::noise_case();
  std::printf("# Accuracy\n\n");
  std::printf(
      "Worst relative max error (max |image - truth| / max |truth|) over the band-limited "
      "Gaussian-blob volumes of `tests/truth/blob_cases.h` (non-cubic odd and even grids, "
      "anisotropic "
      "blobs and voxels, a rotated frame, oblique views, odd and even image sizes, finer and "
      "coarser pixels, a cropped field of view), against their closed-form projections. "
      "The noise column is the white-noise volume of the same file (non-zero borders, energy up "
      "to the Nyquist faces), in its six axis-aligned views against exact voxel sums: the "
      "harder case. The real column is the MRI `stroke_T1.nii.gz` of the shared data (124 x "
      "160 x 140, an oblique direction matrix), its three axis views against exact voxel sums, "
      "in float. `--tolerance` is calibrated on the worst of all columns. "
      "Produced by `build/accuracy_table` (this file is its output).\n\n");
  std::printf(
      "| kernel | width | padding | blobs, float | blobs, double | noise, double | real, float |\n"
      "|---|---|---|---|---|---|---|\n");
  struct K {
    KernelType type;
    int w0, w1;
  };
  const K kernels[] = {{KernelType::nearest, 1, 1},
                       {KernelType::trilinear, 2, 2},
                       {KernelType::hamming_sinc, 2, 8},
                       {KernelType::kaiser_bessel, 2, 8}};
  const double pads[] = {1.25, 1.5, 2.0};
  for (const auto& k : kernels)
    for (int w = k.w0; w <= k.w1; ++w)
      for (double pad : pads) {
        if (quick && pad != 2.0) continue;
        SpectrumOptions opt;
        opt.kernel = k.type;
        opt.kernel_width = w;
        opt.oversampling = pad;
        opt.precision = Precision::single;
        const double ef = cases::worst_blob_error(cs, opt);
        opt.precision = Precision::double_;
        const double ed = cases::worst_blob_error(cs, opt), en = noise_error(noise, opt);
        opt.precision = Precision::single;
        const double er = real_error(real, opt);
        std::printf("| %s | %d | %.2f | %.2e | %.2e | %.2e | %s |\n", to_string(k.type).c_str(), w,
                    pad, ef, ed, en, cell(er).c_str());
        std::fflush(stdout);
      }
  std::printf(
      "\n## Chosen by `--tolerance`\n\n| tolerance | kernel | width | padding | "
      "precision | blobs | noise | real |\n|---|---|---|---|---|---|---|---|\n");
  for (double tol : {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 3e-7}) {
    SpectrumOptions opt;
    opt.tolerance = tol;
    const Settings s = choose_settings(opt);
    std::printf("| %.0e | %s | %d | %.2f | %s | %.2e | %.2e | %s |\n", tol,
                to_string(s.kernel).c_str(), s.width, s.oversampling,
                to_string(s.precision).c_str(), cases::worst_blob_error(cs, opt),
                noise_error(noise, opt), cell(real_error(real, opt)).c_str());
  }
  {
    const SpectrumOptions opt;
    const Settings s = choose_settings(opt);
    std::printf("| default | %s | %d | %.2f | %s | %.2e | %.2e | %s |\n",
                to_string(s.kernel).c_str(), s.width, s.oversampling,
                to_string(s.precision).c_str(), cases::worst_blob_error(cs, opt),
                noise_error(noise, opt), cell(real_error(real, opt)).c_str());
  }
  // The spatial reference
  double worst = 0;
  for (const auto& c : cs) {
    const Volume vol = sample_blobs(c.blobs, c.grid);
    for (const auto& req : c.views) {
      const View view = resolve_view(req, c.grid);
      worst =
          std::max(worst, cases::relative_error(raysum(vol, view), blob_projection(c.blobs, view)));
    }
  }
  std::printf("\n`--method raysum` (trilinear, half-voxel steps): %.2e\n", worst);
  std::printf(
      "\nThe kernel errors above are those of axis views and smooth blobs. At oblique views of "
      "real volumes the quadrature of the slice adds to them. `docs/accuracy-oblique.md` has "
      "those errors against an independent reference, and the cost per view at each tolerance "
      "(`build/oblique_table` reproduces it)."
      "%s\n",
      " Under the Gauss rule (the default; docs/math.md, \"The view as a quadrature\") the "
      "tolerance is one budget, the kernel's row above, a tenth for the rule (bounded "
      "a priori) and a tenth for the image transform; against the exact band-limited projection "
      "the worst errors measured were 3.4e-4, 6.0e-5, 1.0e-5 and 8.3e-8 at 1e-3, 1e-4, 1e-5 and "
      "1e-6 (double) on random noise views, 5.8e-4, 3.5e-5, 5.2e-6 and 9.8e-8 on crops of the "
      "shared volumes (tests/quadrature_test.cpp, tests/quadrature_real_test.cpp). The lattice "
      "(`--quadrature lattice`, docs/math.md, \"The lattice\") bounds no error where the "
      "spectrum is cut at the slice region's edge, as on real volumes.");
  return 0;
}
