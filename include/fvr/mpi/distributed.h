// DistributedSpectrum: a volume's spectrum split over the ranks of an MPI communicator, for
// volumes whose spectrum does not fit one machine.
//
// The padded volume is premultiplied and transformed with FFTW-MPI's distributed real-to-complex
// transform, in slabs of z planes (the non-transposed layout: each rank keeps the planes of the
// half spectrum it transformed). Each rank stores its slab plus the width - 1 planes after it
// (ghost planes) and the Hermitian ghost columns, exchanged once. Every rank makes a view's
// nodes (the Gauss rule's, or the lattice's slice samples) and gathers those whose first z tap
// lies in its slab (the others zero); the values are summed onto rank 0 by one reduction, and
// rank 0 makes the image: each value is gathered by exactly one rank with the same taps as on
// one process, so the images equal the single-process render's.
//
// Every member function is collective over the communicator: all ranks call it with the same
// arguments. Errors are collective too: when any rank fails, every rank throws (fvr::Error, or
// fvr::UsageError for a bad request), with the message of the first rank that failed.
#pragma once

#include <mpi.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fvr/filter.h"
#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

// The planes of the volume one rank reads: [z_first, z_first + z_count).
struct SlabPlanes {
  std::int64_t z_first = 0, z_count = 0;
};

// Runs `f` on every rank of `comm`; if it throws on any rank, every rank throws the first
// failing rank's error (its message prefixed "rank R: " when the communicator has several
// ranks; UsageError stays UsageError).
void collective(MPI_Comm comm, const std::function<void()>& f);

// Whether the exception in flight on this thread was thrown by collective() (every rank has it)
// rather than by one rank alone; a caller that catches one rank's error must still agree on it
// (collective() rethrowing it) before the ranks part.
bool error_agreed();

// Collective: whether the ranks of `comm` run on more than one node (more than one
// shared-memory domain, MPI_COMM_TYPE_SHARED), where a reduction crosses a network and
// pipelining the views' reductions can hide it (DistributedSpectrum::project).
bool spans_nodes(MPI_Comm comm);

class DistributedSpectrum {
 public:
  // The volume planes rank `rank` of `comm` needs for a volume of `size` with these options:
  // those inside its slab of the padded grid (FFTW-MPI's distribution; ranks past the volume's
  // last plane hold padding only and read none).
  static SlabPlanes planes(MPI_Comm comm, std::array<std::int64_t, 3> size,
                           const SpectrumOptions& options);

  // Bytes of this rank's spectrum slab (ghost planes and the transform's work space included).
  static double estimate_bytes(MPI_Comm comm, std::array<std::int64_t, 3> size,
                               const SpectrumOptions& options);

  // Builds the distributed spectrum from each rank's slab of the volume (planes(): the same
  // geometry on every rank). Throws for NaN or infinite voxels (counted over all ranks), a
  // Hartley transform, or a slab larger than its rank's memory limit (checked before
  // allocating).
  DistributedSpectrum(MPI_Comm comm, const VolumeSlab& slab, const SpectrumOptions& options);
  ~DistributedSpectrum();
  DistributedSpectrum(const DistributedSpectrum&) = delete;
  DistributedSpectrum& operator=(const DistributedSpectrum&) = delete;

  // Renders a view: the image on rank 0, an empty image (0 x 0) on the others; `stats` on
  // every rank. The same quadrature and nodes as Spectrum::project. Energy thresholding is not
  // offered (its bricks span the slabs): fvr::UsageError.
  Image project(const View& view, const ProjectOptions& options = {},
                ProjectStats* stats = nullptr) const;

  // Renders the views in order; `sink` receives each image and its statistics on rank 0 (it
  // is never called on the others). `pipelined`: each view's reduction (MPI_Ireduce) runs while
  // the next view is resampled, for networks that progress it meanwhile; off, each reduction
  // ends first (MPI_Reduce), which measured faster on one machine's shared memory
  // (docs/scaling.md).
  void project(
      const std::vector<View>& views,
      const std::function<void(std::size_t index, Image&& image, const ProjectStats&)>& sink,
      const ProjectOptions& options = {}, bool pipelined = false) const;

  int rank() const;
  int ranks() const;
  const VolumeGeometry& geometry() const;
  const Settings& settings() const;
  const Kernel& kernel() const;
  std::array<std::int64_t, 3> padded_size() const;
  std::size_t bytes() const;      // this rank's slab
  std::size_t max_bytes() const;  // the largest rank's slab
  // Bytes every rank but 0 sent for the views rendered so far (the reductions of their node
  // values or half slices), and the views' count.
  double sent_bytes() const;
  std::size_t views_rendered() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace fvr
