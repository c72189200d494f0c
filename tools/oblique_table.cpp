// Oblique views of real volumes against the independent band-limited reference
// (tests/truth/reference_projection.h): the table of docs/accuracy.md, "Oblique views of real
// volumes" (docs/accuracy-oblique.md). Rerun: build/oblique_table [--data DIR] [--volume NAME]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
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
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--data") == 0 && i + 1 < argc) data = argv[++i];
    if (std::strcmp(argv[i], "--volume") == 0 && i + 1 < argc) only = argv[++i];
  }
  struct Column {
    double tolerance;
    Quadrature quadrature;
  };
  const Column columns[] = {{0, Quadrature::gauss},
                            {1e-4, Quadrature::gauss},
                            {1e-5, Quadrature::gauss},
                            {0, Quadrature::lattice}};
  std::printf(
      "# Accuracy at oblique views of real volumes\n\n"
      "Relative max error (max |image - reference| / max |reference|) of fvr's float renders "
      "of every shared volume, three views each (azimuth 30, elevation 20; azimuth -65, "
      "elevation -35, roll 10; azimuth 100, elevation 0), 220 x 220 pixels at the smallest "
      "voxel spacing, against the independent float64 reference of "
      "`tests/truth/reference_projection.h`: the slice of the voxels' spectrum as a 2-D "
      "non-uniform "
      "DFT of their projected positions (no 3-D spectrum, no resampling kernel), cut to the "
      "Nyquist box and the image's band with trapezoid weights, inverse transformed with a "
      "period of 32 (16 where 32 does not fit in memory) times the volume's largest side. The "
      "third column is the reference's own convergence: the same at half that period; where it "
      "is not far below an error, the error is partly the reference's (`docs/accuracy-exact.md` "
      "judges against the exact band-limited projection instead, on crops and at pixels). Each "
      "cell: the error, the median time per view (%d threads) and the view's nodes in "
      "thousands (the Gauss rule's, or the lattice's slice samples). Allowed: 1e-3, 1e-4 and "
      "2e-5; the lattice (`--quadrature lattice`, the paper's fixed period of twice the side) "
      "bounds none. Produced by `build/oblique_table` (this file is its output).\n\n",
      hardware_threads());
  std::printf(
      "| volume | view | reference: half its period vs it | default (1e-3) | --tolerance 1e-4 | "
      "--tolerance 1e-5 | --quadrature lattice |\n|---|---|---|---|---|---|---|\n");
  for (const auto& c : cases::kSharedVolumes) {
    if (!only.empty() && only != c.path) continue;
    Volume vol;
    try {
      vol = io::read_volume(data + "/" + c.path, available_memory() / 2);
    } catch (const Error& e) {
      std::fprintf(stderr, "skipping %s: %s\n", c.path, e.what());
      continue;
    }
    std::vector<View> views = cases::oblique_views(vol);
    ViewRequest level;
    level.azimuth = 100;
    level.width = level.height = 220;
    views.push_back(resolve_view(level, vol.geometry()));
    std::vector<Image> ref16;
    std::vector<std::string> cells(views.size());
    for (std::size_t i = 0; i < views.size(); ++i) {
      const double f = cases::reference_factor(vol, views[i]);
      ref16.push_back(reference::band_limited_projection(vol, views[i], f));
      const Image ref8 = reference::band_limited_projection(vol, views[i], f / 2);
      char b[64];
      std::snprintf(b, sizeof b, "%.1e (%.0fx)", reference::relative_error(ref8, ref16[i]), f);
      cells[i] = b;
    }
    for (const Column& col : columns) {
      SpectrumOptions opt;
      opt.tolerance = col.tolerance;
      opt.quadrature = col.quadrature;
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
        // (the lattice's samples: its half slice)
        const double nodes = col.quadrature == Quadrature::gauss
                                 ? static_cast<double>(st.nodes)
                                 : std::pow(st.period / views[i].pixel_spacing, 2) / 2;
        char b[96];
        std::snprintf(b, sizeof b, " | %.1e (%.0f ms, %.0fk)", err, median_ms(ms), nodes / 1e3);
        cells[i] += b;
      }
    }
    for (std::size_t i = 0; i < views.size(); ++i)
      std::printf("| %s | %zu | %s |\n", c.name, i + 1, cells[i].c_str());
    std::fflush(stdout);
  }
  std::printf(
      "\nWhere the third column is not far below an error (the elevation-0 views of headsq, "
      "headmr and seg3D_MR), the error is the reference's own: its period folds what the Gauss "
      "rule integrates exactly, and `docs/accuracy-exact.md` measures every view against the "
      "exact projection instead. The lattice at its fixed period costs 0.25 to 2.5 times the "
      "Gauss rule per view, and misses the default tolerance where the spectrum is cut at the "
      "region's edge "
      "(docs/math.md, \"The lattice\").\n");
  return 0;
}
