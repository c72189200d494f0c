// build/exact_table: the Gauss quadrature and the lattice on every shared volume (two oblique
// views and an elevation-0 view, 220 x 220 pixels) against the exact band-limited projection
// (tests/truth/exact_projection.h: the voxels' DTFT integrated in closed form over the slice's
// region, no quadrature) at 12 pixels of each view, every tolerance. Prints the Markdown of
// docs/accuracy-exact.md. Minutes: the truth costs voxels x pixels.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "oblique_cases.h"
#include "truth/exact_projection.h"

using namespace fvr;

namespace {

struct Pixel {
  int a, b;
};

// The exact projection at some pixels (in double), every voxel counted.
std::vector<double> exact_at(const Volume& vol, const View& view, const std::vector<Pixel>& px) {
  const truth::ExactProjection exact(vol, view);
  std::vector<double> out;
  for (const Pixel& p : px) out.push_back(exact.at_parallel(p.a, p.b));
  return out;
}

}  // namespace

int main() {
  const std::string data = FVR_SHARED_DATA;
  struct Setting {
    const char* name;
    Quadrature q;
    double tolerance;
    Precision precision;
  };
  const Setting settings[] = {{"gauss", Quadrature::gauss, 0, Precision::single},
                              {"gauss 1e-4", Quadrature::gauss, 1e-4, Precision::single},
                              {"gauss 1e-5", Quadrature::gauss, 1e-5, Precision::single},
                              {"gauss 1e-6 double", Quadrature::gauss, 1e-6, Precision::double_},
                              {"lattice", Quadrature::lattice, 0, Precision::single},
                              {"lattice 1e-5", Quadrature::lattice, 1e-5, Precision::single}};
  std::printf("# Accuracy against the exact projection\n\n");
  std::printf(
      "Every shared volume, whole, at two oblique views (azimuth 30, elevation 20; azimuth -65, "
      "elevation -35, roll 10) and an elevation-0 view (azimuth 50), 220 x 220 pixels at the "
      "smallest voxel spacing, against the exact band-limited projection "
      "(`tests/truth/exact_projection.h`: the voxels' DTFT integrated over the slice's region in "
      "closed form, exact to double rounding) at 12 pixels of each view (a 4 x 3 grid over the "
      "image's central half). Error: max |image - truth| over those pixels / max |image| of the "
      "double-precision Gauss render (the image's peak). The allowed errors: 1e-3 (default), "
      "1e-4, 2e-5 (1e-5) and 2e-6 (1e-6, double). Made by `build/exact_table`.\n\n");
  std::printf("| volume | view |");
  for (const Setting& s : settings) std::printf(" %s |", s.name);
  std::printf("\n|---|---|");
  for (std::size_t i = 0; i < std::size(settings); ++i) std::printf("---|");
  std::printf("\n");
  std::vector<Pixel> px;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) px.push_back({55 + 110 * i / 3, 55 + 110 * j / 2});
  for (const auto& sv : cases::kSharedVolumes) {
    Volume vol;
    try {
      vol = io::read_volume(data + "/" + sv.path, available_memory());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", sv.path, e.what());
      continue;
    }
    std::vector<View> views = cases::oblique_views(vol);
    ViewRequest flat;
    flat.azimuth = 50;
    flat.width = flat.height = 220;
    views.push_back(resolve_view(flat, vol.geometry()));
    std::vector<std::vector<double>> truths;
    for (const View& v : views) truths.push_back(exact_at(vol, v, px));
    std::vector<std::vector<Image>> images(std::size(settings));
    for (std::size_t s = 0; s < std::size(settings); ++s) {
      SpectrumOptions o;
      o.quadrature = settings[s].q;
      o.tolerance = settings[s].tolerance;
      if (o.tolerance > 0) o.precision = settings[s].precision;
      const Spectrum sp(vol, o);
      for (const View& v : views) images[s].push_back(sp.project(v));
    }
    const char* names[] = {"az 30, el 20", "az -65, el -35", "az 50, el 0"};
    for (std::size_t v = 0; v < views.size(); ++v) {
      double peak = 0;
      for (float p : images[3][v].pixels) peak = std::max(peak, std::abs(double(p)));
      std::printf("| %s | %s |", sv.name, names[v]);
      for (std::size_t s = 0; s < std::size(settings); ++s) {
        double worst = 0;
        for (std::size_t q = 0; q < px.size(); ++q)
          worst = std::max(worst, std::abs(images[s][v].at(px[q].a, px[q].b) - truths[v][q]));
        std::printf(" %.1e |", worst / peak);
      }
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  return 0;
}
