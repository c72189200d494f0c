// fvr render under mpiexec: the volume read once and split into slabs, the distributed
// spectrum built, every view rendered by all ranks and handed to the sink on rank 0.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "fvr/io/source.h"
#include "fvr/renderer.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "progress.h"

namespace fvr::cli {

struct DistributedRequest {
  io::SourceOptions source;
  SpectrumOptions spectrum;
  ProjectOptions project;
  // The views, from the volume's geometry (every rank resolves them alike).
  std::function<std::vector<View>(const VolumeGeometry&)> views;
  // Each view's image, on rank 0 only, in order.
  std::function<void(std::size_t index, Image&& image)> sink;
  // The views' reductions: "blocking" (each ends before the next view), "pipelined" (each
  // under way while the next view is resampled) or "auto" (pipelined when the ranks span more
  // than one node: on one node's shared memory blocking measured faster, docs/scaling.md).
  std::string reduction = "auto";
};

struct DistributedResult {
  std::vector<View> views;
  std::string description;  // of the source (rank 0)
  std::string settings;     // of the spectrum
  RenderReport report;
  double prepared_s = 0;
  int ranks = 1;
  double max_slab_bytes = 0;
  double sent_bytes = 0;   // the reductions' bytes over all views
  bool pipelined = false;  // the reductions (DistributedRequest::reduction resolved)
};

// Collective: rank 0's volume (`volume`, null on the other ranks) split into each rank's slab
// for a distributed spectrum of these options (rank 0 keeps its volume).
VolumeSlab split_volume(const Volume* volume, const SpectrumOptions& options);

// Collective over MPI_COMM_WORLD; errors are every rank's (the first failing rank's message).
// Refuses (UsageError) what the distributed spectrum does not do: a raysum, the Hartley
// transform, energy thresholding, colour, --background auto.
DistributedResult render_distributed(const DistributedRequest& request, Progress& progress);

}  // namespace fvr::cli
