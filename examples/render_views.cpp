// Using fvr as a library: load a volume, build its spectrum once, render a few views.
//
//   render_views [VOLUME] [OUT_PREFIX]
//
// Without a volume it uses the built-in Shepp-Logan phantom. Writes OUT_PREFIX_0.png ... and
// prints the time of the one-off preprocessing and of each view.
#include <chrono>
#include <cstdio>
#include <string>

#include "fvr/error.h"
#include "fvr/io/image_output.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"

int main(int argc, char** argv) {
  using clock = std::chrono::steady_clock;
  const std::string prefix = argc > 2 ? argv[2] : "view";
  try {
    // Load: any ITK-readable volume, or a phantom
    const fvr::Volume volume =
        argc > 1 ? fvr::io::read_volume(argv[1], fvr::available_memory()) : fvr::shepp_logan(96);

    // Preprocess once: pad, premultiply, 3-D FFT. Ask for an accuracy, not a kernel.
    fvr::SpectrumOptions options;
    options.tolerance = 1e-4;
    auto t0 = clock::now();
    const fvr::Spectrum spectrum(volume, options);
    std::printf("spectrum: %s, %.3f s\n", spectrum.kernel().name().c_str(),
                std::chrono::duration<double>(clock::now() - t0).count());

    // Every view is a cheap slice of the same spectrum
    const fvr::VolumeGeometry& geometry = spectrum.geometry();
    for (int i = 0; i < 4; ++i) {
      fvr::ViewRequest request;
      request.azimuth = 30.0 * i;
      request.elevation = 15;
      const fvr::View view = fvr::resolve_view(request, geometry);
      t0 = clock::now();
      const fvr::Image image = spectrum.project(view);
      const double ms = 1e3 * std::chrono::duration<double>(clock::now() - t0).count();
      const std::string path = prefix + "_" + std::to_string(i) + ".png";
      fvr::io::OutputOptions out;
      out.invert = true;
      fvr::io::write_image(image, path, out);
      std::printf("%s: %dx%d in %.1f ms\n", path.c_str(), image.width, image.height, ms);
    }
  } catch (const fvr::Error& e) {
    std::fprintf(stderr, "render_views: %s\n", e.what());
    return 1;
  }
  return 0;
}
