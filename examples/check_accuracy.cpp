// Using fvr's core alone (no file IO): the Fourier projection of random Gaussian blobs against
// their closed-form line integrals, at a few views and accuracy targets.
//
//   check_accuracy
//
// Prints the worst error relative to the projection's peak for each tolerance; exits 1 when a
// tolerance is missed.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fvr/error.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"

int main() {
  try {
    const fvr::VolumeGeometry grid{{64, 60, 56}, {1, 1.2, 0.9}, {-30, -35, -25}, {}};
    const auto blobs = fvr::random_blobs(grid, 6, 7, true);
    const fvr::Volume volume = fvr::sample_blobs(blobs, grid);
    bool ok = true;
    for (double tolerance : {1e-2, 1e-3, 1e-4}) {
      fvr::SpectrumOptions options;
      options.tolerance = tolerance;
      const fvr::Spectrum spectrum(volume, options);
      double worst = 0;
      for (double azimuth : {0.0, 25.0, 61.0}) {
        fvr::ViewRequest request;
        request.azimuth = azimuth;
        request.elevation = 20;
        const fvr::View view = fvr::resolve_view(request, grid);
        const fvr::Image image = spectrum.project(view);
        const fvr::Image truth = fvr::blob_projection(blobs, view);
        double peak = 0, error = 0;
        for (std::size_t i = 0; i < truth.pixels.size(); ++i) {
          peak = std::max(peak, std::abs(double(truth.pixels[i])));
          error = std::max(error, std::abs(double(image.pixels[i]) - truth.pixels[i]));
        }
        worst = std::max(worst, error / peak);
      }
      std::printf("tolerance %.0e: %s, worst error %.2e\n", tolerance,
                  spectrum.kernel().name().c_str(), worst);
      ok = ok && worst <= tolerance;
    }
    return ok ? 0 : 1;
  } catch (const fvr::Error& e) {
    std::fprintf(stderr, "check_accuracy: %s\n", e.what());
    return 1;
  }
}
