#include "distributed_render.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "fvr/error.h"
#include "fvr/io/source.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"
#include "fvr/mpi/distributed.h"
#include "fvr/renderer.h"
#include "mpi_session.h"
#include "progress.h"
#include "render_session.h"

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

// What the slabs are made from: the source, and the spectrum options their planes follow
struct Request {
  const io::SourceOptions& source;
  const SpectrumOptions& spectrum;
};

// Rank 0 reads the volume (its --hu, --nan-as, --background VALUE applied) and sends each rank
// the planes of its slab (split_volume), then frees it.
VolumeSlab scatter_volume(const Request& r, Progress& progress, std::string& description) {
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
VolumeSlab read_planes(const Request& r, Progress& progress, std::string& description) {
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
VolumeSlab load_slab(const Request& r, Progress& progress, std::string& description) {
  int stream = 0;
  if (mpi_rank() == 0)
    stream =
        !r.source.input.empty() && !io::has_colour(r.source) && io::can_read_planes(r.source.input);
  MPI_Bcast(&stream, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return stream ? read_planes(r, progress, description) : scatter_volume(r, progress, description);
}

}  // namespace

namespace {

// Refuses (UsageError, on every rank) what the distributed spectrum does not do.
void check_distributable(const io::SourceOptions& source, const RenderOptions& options) {
  collective(MPI_COMM_WORLD, [&] {
    if (options.method == RenderMethod::raysum)
      throw UsageError("--method raysum runs on one process; not under mpiexec");
    if (options.spectrum.transform == Transform::hartley)
      throw UsageError("--transform hartley runs on one process; not under mpiexec");
    if (options.project.energy_threshold > 0)
      throw UsageError("--energy-threshold runs on one process; not under mpiexec");
    if (options.spectrum.measure_plans)
      throw UsageError("--plan measure runs on one process; not under mpiexec");
    if (source.background == io::SourceOptions::Background::border_median)
      throw UsageError("--background auto needs the whole volume; under mpiexec give a value");
  });
}

class DistributedSession : public RenderSession {
 public:
  DistributedSession(const io::SourceOptions& source, const RenderOptions& options,
                     const std::string& reduction, Progress& progress)
      : reduction_(reduction), lighting_(options.project.lighting) {
    check_distributable(source, options);
    SpectrumOptions spectrum = options.spectrum;
    if (spectrum.threads <= 0) spectrum.threads = mpi_default_threads();
    spectrum.progress = [&progress](const std::string& s, double f) { progress.update(s, f); };
    VolumeSlab slab = load_slab({source, spectrum}, progress, description_);
    grid_ = slab.geometry;
    spectrum_.emplace(MPI_COMM_WORLD, slab, spectrum);
    std::vector<float>().swap(slab.data);  // the spectrum holds the voxels now
    prepared_s_ = progress.seconds();
    const int ranks = mpi_size();
    settings_ = describe_settings(spectrum_->settings(), spectrum_->kernel()) + ", " +
                std::to_string(ranks) + " rank" + (ranks > 1 ? "s" : "");
    project_ = with_default_cutoff(options.project, grid_);
  }

  bool writes() const override { return mpi_rank() == 0; }
  const VolumeGeometry& grid() const override { return grid_; }
  void together(const std::function<void()>& f) const override { collective(MPI_COMM_WORLD, f); }

  void render(const std::vector<View>& views, const ImagesSink& sink, RenderReport& report,
              const std::vector<Ctf>& ctfs) override {
    if (!ctfs.empty())
      throw UsageError("--ctf with a STAR file's CTFs runs on one process; not under mpiexec");
    // (one view has nothing to overlap)
    pipelined_ = views.size() > 1 && (reduction_ == "pipelined" ||
                                      (reduction_ == "auto" && spans_nodes(MPI_COMM_WORLD)));
    spectrum_->project(
        views,
        [&](std::size_t i, Image&& img, const ProjectStats& st) {
          report.add(st);
          std::vector<Image> images;
          images.push_back(std::move(img));
          sink(i, std::move(images));
        },
        project_, pipelined_);
  }

  std::string what(const std::vector<View>& views) const override {
    const double per_view = spectrum_->sent_bytes() / std::max<std::size_t>(1, views.size());
    return description_ + " (" + settings_ +
           (lighting_.active() ? ", " + lighting_.describe() : "") + "; slab at most " +
           format_bytes(static_cast<double>(spectrum_->max_bytes())) + " per rank, " +
           format_bytes(per_view) + " reduced per view, " +
           (pipelined_ ? "pipelined" : "blocking") + ")";
  }

 private:
  std::string reduction_, description_, settings_;
  Lighting lighting_;
  VolumeGeometry grid_;
  ProjectOptions project_;
  std::optional<DistributedSpectrum> spectrum_;
  bool pipelined_ = false;
};

}  // namespace

std::unique_ptr<RenderSession> distributed_session(const io::SourceOptions& source,
                                                   const RenderOptions& options,
                                                   const std::string& reduction,
                                                   Progress& progress) {
  return std::make_unique<DistributedSession>(source, options, reduction, progress);
}

}  // namespace fvr::cli
