// Using fvr's distributed spectrum (fvr::mpi): every rank holds a slab of the volume's planes
// and of its spectrum; each view is resampled by all ranks and made on rank 0.
//
//   mpiexec -np 2 distributed_views
//
// Each rank builds the same phantom here and keeps its own planes (a real program reads only
// those, as fvr render does with fvr::io::read_volume_planes). Rank 0 checks the views against
// the single-process spectrum (both on the lattice's rule) and prints the difference; exit 1
// when it exceeds 1e-6.
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "fvr/error.h"
#include "fvr/mpi/distributed.h"
#include "fvr/phantom.h"
#include "fvr/spectrum.h"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1, status = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  try {
    const fvr::Volume volume = fvr::shepp_logan(64);
    fvr::SpectrumOptions options;
    options.tolerance = 1e-4;
    // A distributed spectrum integrates its views on the lattice (the only rule it has so far):
    // the single-process spectrum it is checked against does too
    options.quadrature = fvr::Quadrature::lattice;

    // This rank's planes of the volume, then the distributed spectrum (collective)
    const fvr::SlabPlanes planes =
        fvr::DistributedSpectrum::planes(MPI_COMM_WORLD, volume.size, options);
    fvr::VolumeSlab slab;
    slab.geometry = volume.geometry();
    slab.z_first = planes.z_first;
    slab.z_count = planes.z_count;
    const std::size_t plane = static_cast<std::size_t>(volume.size[0] * volume.size[1]);
    slab.data.assign(
        volume.data.begin() + static_cast<long>(plane * planes.z_first),
        volume.data.begin() + static_cast<long>(plane * (planes.z_first + planes.z_count)));
    const fvr::DistributedSpectrum spectrum(MPI_COMM_WORLD, slab, options);

    // Views: collective; the images on rank 0
    fvr::ViewRequest request;
    request.elevation = 25;
    double worst = 0;
    const fvr::Spectrum* whole = nullptr;
    std::unique_ptr<fvr::Spectrum> one;
    if (rank == 0) {
      one = std::make_unique<fvr::Spectrum>(volume, options);
      whole = one.get();
    }
    for (double azimuth : {0.0, 30.0, 75.0}) {
      request.azimuth = azimuth;
      const fvr::View view = fvr::resolve_view(request, volume.geometry());
      const fvr::Image image = spectrum.project(view);
      if (rank != 0) continue;
      const fvr::Image expected = whole->project(view);
      double peak = 0, diff = 0;
      for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        peak = std::max(peak, std::abs(double(expected.pixels[i])));
        diff = std::max(diff, std::abs(double(image.pixels[i]) - expected.pixels[i]));
      }
      worst = std::max(worst, diff / peak);
    }
    if (rank == 0) {
      std::printf(
          "%d ranks, slab at most %.1f MiB of %.1f MiB: views differ from one process by "
          "%.1e of their peak\n",
          ranks, spectrum.max_bytes() / 1048576.0, whole->bytes() / 1048576.0, worst);
      status = worst <= 1e-6 ? 0 : 1;
    }
  } catch (const fvr::Error& e) {
    if (rank == 0) std::fprintf(stderr, "distributed_views: %s\n", e.what());
    status = 1;
  }
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return status;
}
