#include "distributed_render.h"

#include <algorithm>
#include <cstring>
#include <optional>
#include <utility>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/mpi/distributed.h"
#include "mpi_session.h"

namespace fvr::cli {

namespace {

// Rank 0's geometry on every rank, byte for byte (the views are resolved from it alike).
void broadcast(VolumeGeometry& g) {
  MPI_Bcast(&g, sizeof g, MPI_BYTE, 0, MPI_COMM_WORLD);
}

// Floats from rank 0 to rank `to`, in pieces whose counts fit an int.
void transfer(float* data, std::size_t n, int to, bool sending) {
  constexpr std::size_t piece = std::size_t{1} << 28;
  for (std::size_t at = 0; at < n; at += piece) {
    const int k = static_cast<int>(std::min(piece, n - at));
    if (sending)
      MPI_Send(data + at, k, MPI_FLOAT, to, 0, MPI_COMM_WORLD);
    else
      MPI_Recv(data + at, k, MPI_FLOAT, 0, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
}

}  // namespace

VolumeSlab split_volume(const Volume* volume, const SpectrumOptions& options) {
  const int rank = mpi_rank(), size = mpi_size();
  VolumeGeometry geometry;
  if (rank == 0) geometry = volume->geometry();
  broadcast(geometry);
  // Every rank's planes, known to rank 0
  const SlabPlanes mine = DistributedSpectrum::planes(MPI_COMM_WORLD, geometry.size, options);
  std::vector<std::int64_t> all(2 * static_cast<std::size_t>(size));
  const std::int64_t pair[2] = {mine.z_first, mine.z_count};
  MPI_Gather(pair, 2, MPI_INT64_T, all.data(), 2, MPI_INT64_T, 0, MPI_COMM_WORLD);
  VolumeSlab slab;
  slab.geometry = geometry;
  slab.z_first = mine.z_first;
  slab.z_count = mine.z_count;
  const std::size_t plane = static_cast<std::size_t>(geometry.size[0] * geometry.size[1]);
  collective(MPI_COMM_WORLD, [&] { slab.data.resize(plane * mine.z_count); });
  if (rank == 0) {
    float* data = const_cast<float*>(volume->data.data());  // MPI_Send's buffer is only read
    for (int q = 1; q < size; ++q)
      transfer(data + plane * all[2 * q], plane * all[2 * q + 1], q, true);
    std::copy_n(volume->data.begin() + static_cast<std::ptrdiff_t>(plane * mine.z_first),
                plane * mine.z_count, slab.data.begin());
  } else {
    transfer(slab.data.data(), slab.data.size(), 0, false);
  }
  return slab;
}

namespace {

// Rank 0 reads the volume (its --hu, --nan-as, --background VALUE applied) and sends each rank
// the planes of its slab (split_volume), then frees it.
VolumeSlab scatter_volume(const DistributedRequest& r, Progress& progress,
                          std::string& description) {
  std::optional<Volume> volume;
  collective(MPI_COMM_WORLD, [&] {
    if (io::has_colour(r.source))
      throw UsageError("colour renders run on one process; not under mpiexec");
    if (mpi_rank() != 0) return;
    io::Source source;
    try {
      source = io::load_source(
          r.source, [&progress](const std::string& s, double f) { progress.update(s, f); });
    } catch (const io::NonFiniteVoxels& e) {
      throw Error(std::string(e.what()) + "; pass --nan-as VALUE to replace them");
    }
    if (source.channels.size() != 1)
      throw UsageError("colour renders run on one process; not under mpiexec");
    description = source.description;
    volume = std::move(source.channels[0]);
  });
  return split_volume(volume ? &*volume : nullptr, r.spectrum);
}

// Every rank reads its own planes of the file (a format ITK streams), then prepares them as
// the source options say (--nan-as, --hu, --background VALUE; NaN voxels counted over all ranks).
VolumeSlab read_planes(const DistributedRequest& r, Progress& progress, std::string& description) {
  const io::SourceOptions& o = r.source;
  std::array<std::int64_t, 3> size{};
  collective(MPI_COMM_WORLD, [&] {
    if (mpi_rank() == 0) size = io::read_volume_info(o.input).size;
  });
  MPI_Bcast(size.data(), 3, MPI_INT64_T, 0, MPI_COMM_WORLD);
  progress.update("reading", 0);
  const SlabPlanes mine = DistributedSpectrum::planes(MPI_COMM_WORLD, size, r.spectrum);
  VolumeSlab slab;
  collective(MPI_COMM_WORLD, [&] {
    slab = io::read_volume_planes(o.input, mine.z_first, mine.z_count, available_memory());
  });
  broadcast(slab.geometry);
  // The voxels as load_source prepares them
  Volume v;
  static_cast<VolumeGeometry&>(v) = slab.geometry;
  v.size[2] = slab.z_count;
  v.data = std::move(slab.data);
  long bad = static_cast<long>(count_nonfinite(v));
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  if (bad > 0 && !o.nan_as)
    throw Error("the volume has " + std::to_string(bad) +
                " NaN or infinite voxels; pass --nan-as VALUE to replace them");
  collective(MPI_COMM_WORLD, [&] { io::prepare_volume(v, o); });
  slab.data = std::move(v.data);
  description = o.input + " (" + std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" +
                std::to_string(size[2]) + ", read in slabs)";
  return slab;
}

// The slabs: read by each rank where the file's format allows, else scattered by rank 0.
VolumeSlab load_slab(const DistributedRequest& r, Progress& progress, std::string& description) {
  int stream = 0;
  if (mpi_rank() == 0)
    stream =
        !r.source.input.empty() && !io::has_colour(r.source) && io::can_read_planes(r.source.input);
  MPI_Bcast(&stream, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return stream ? read_planes(r, progress, description) : scatter_volume(r, progress, description);
}

}  // namespace

DistributedResult render_distributed(const DistributedRequest& r, Progress& progress) {
  DistributedResult out;
  out.ranks = mpi_size();
  collective(MPI_COMM_WORLD, [&] {
    if (r.spectrum.transform == Transform::hartley)
      throw UsageError("--transform hartley runs on one process; not under mpiexec");
    if (r.project.energy_threshold > 0)
      throw UsageError("--energy-threshold runs on one process; not under mpiexec");
    if (r.spectrum.measure_plans)
      throw UsageError("--plan measure runs on one process; not under mpiexec");
    if (r.source.background == io::SourceOptions::Background::border_median)
      throw UsageError("--background auto needs the whole volume; under mpiexec give a value");
  });
  SpectrumOptions options = r.spectrum;
  if (options.threads <= 0) options.threads = mpi_default_threads();
  options.progress = [&progress](const std::string& s, double f) { progress.update(s, f); };
  VolumeSlab slab = load_slab(r, progress, out.description);
  const DistributedSpectrum spectrum(MPI_COMM_WORLD, slab, options);
  std::vector<float>().swap(slab.data);  // the spectrum holds the voxels now
  out.prepared_s = progress.seconds();
  out.settings = describe_settings(spectrum.settings(), spectrum.kernel()) + ", " +
                 std::to_string(out.ranks) + " rank" + (out.ranks > 1 ? "s" : "");
  out.max_slab_bytes = static_cast<double>(spectrum.max_bytes());
  collective(MPI_COMM_WORLD, [&] { out.views = r.views(slab.geometry); });
  const ProjectOptions project = with_default_cutoff(r.project, slab.geometry);
  // (one view has nothing to overlap)
  out.pipelined = out.views.size() > 1 && (r.reduction == "pipelined" ||
                                           (r.reduction == "auto" && spans_nodes(MPI_COMM_WORLD)));
  spectrum.project(
      out.views,
      [&](std::size_t i, Image&& img, const ProjectStats& st) {
        out.report.add(st);
        r.sink(i, std::move(img));
      },
      project, out.pipelined);
  out.sent_bytes = spectrum.sent_bytes();
  return out;
}

}  // namespace fvr::cli
