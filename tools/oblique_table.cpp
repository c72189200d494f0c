// Oblique views of real volumes against the independent band-limited reference
// (tools/reference_projection.h): the table of docs/accuracy.md, "Oblique views of real
// volumes". Rerun: build/oblique_table [--data DIR] [--periods] [--volume NAME]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "fvr/io/volume_io.h"
#include "oblique_cases.h"
#include "reference_projection.h"

using namespace fvr;

namespace {

double median_ms(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = FVR_SHARED_DATA, only;
  bool periods = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--data") == 0 && i + 1 < argc) data = argv[++i];
    if (std::strcmp(argv[i], "--volume") == 0 && i + 1 < argc) only = argv[++i];
    if (std::strcmp(argv[i], "--periods") == 0) periods = true;
  }
  const double tolerances[] = {0, 1e-4, 1e-5};
  if (!periods)
    std::printf(
        "# Accuracy at oblique views of real volumes\n\n"
        "Relative max error (max |image - reference| / max |reference|) of fvr's float renders "
        "of every shared volume, two oblique views each (azimuth 30, elevation 20; azimuth -65, "
        "elevation -35, roll 10), 220 x 220 pixels at the smallest voxel spacing, against the "
        "independent float64 reference of `tools/reference_projection.h`: the slice of the "
        "voxels' spectrum as a 2-D non-uniform DFT of their projected positions (no 3-D "
        "spectrum, no resampling kernel), cut to the Nyquist box and the image's band with "
        "trapezoid weights, inverse transformed with a period of 32 (16 where 32 does not fit "
        "in memory) times the volume's largest side. The third column is the reference's own "
        "convergence: the same at half that period. Each cell: the error, the median time per "
        "view (%d threads), and the period the view chose, in units of the volume's largest "
        "side. Allowed: 1e-3, 1e-4 and 2e-5. Produced by `build/oblique_table` (this file is "
        "its output).\n\n",
        hardware_threads());
  if (periods)
    std::printf(
        "| volume | view | tolerance | period | error | ms/view |\n|---|---|---|---|---|---|\n");
  else
    std::printf(
        "| volume | view | reference: half its period vs it | default (1e-3) | --tolerance 1e-4 | "
        "--tolerance 1e-5 |\n|---|---|---|---|---|---|\n");
  for (const auto& c : cases::kSharedVolumes) {
    if (!only.empty() && only != c.path) continue;
    Volume vol;
    try {
      vol = io::read_volume(data + "/" + c.path, available_memory() / 2);
    } catch (const Error& e) {
      std::fprintf(stderr, "skipping %s: %s\n", c.path, e.what());
      continue;
    }
    const auto views = cases::oblique_views(vol);
    double side = 0;
    for (int a = 0; a < 3; ++a) side = std::max(side, vol.size[a] * vol.spacing[a]);
    std::vector<Image> ref16, ref8;
    std::vector<std::string> cells(views.size());
    for (std::size_t i = 0; i < views.size(); ++i) {
      const double f = cases::reference_factor(vol, views[i]);
      ref16.push_back(reference::band_limited_projection(vol, views[i], f));
      ref8.push_back(reference::band_limited_projection(vol, views[i], f / 2));
      char b[64];
      std::snprintf(b, sizeof b, "%.1e (%.0fx)", reference::relative_error(ref8[i], ref16[i]), f);
      cells[i] = b;
    }
    for (double tol : tolerances) {
      const std::vector<double> factors =
          periods ? std::vector<double>{2, 3, 4, 6, 8} : std::vector<double>{0};
      for (double factor : factors) {
        SpectrumOptions opt;
        opt.tolerance = tol;
        opt.period = factor;
        const Spectrum spectrum(vol, opt);
        for (std::size_t i = 0; i < views.size(); ++i) {
          std::vector<double> ms;
          Image img;
          ProjectStats st;
          for (int rep = 0; rep < 3; ++rep) {
            const auto t0 = std::chrono::steady_clock::now();
            img = spectrum.project(views[i], {}, &st);
            ms.push_back(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                    .count());
          }
          const double err = reference::relative_error(img, ref16[i]);
          char b[96];
          if (periods) {
            std::printf("| %s | %zu | %s | %.0f | %.2e | %.1f |\n", c.name, i + 1,
                        tol > 0 ? std::to_string(tol).c_str() : "default",
                        spectrum.settings().period, err, median_ms(ms));
          } else {
            std::snprintf(b, sizeof b, " | %.1e (%.0f ms, %.0fx)", err, median_ms(ms),
                          st.period / side);
            cells[i] += b;
          }
        }
      }
    }
    if (!periods)
      for (std::size_t i = 0; i < views.size(); ++i)
        std::printf("| %s | %zu | %s |\n", c.name, i + 1, cells[i].c_str());
    std::fflush(stdout);
  }
  return 0;
}
