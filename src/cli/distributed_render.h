// The volume split into the slabs of a distributed spectrum (fvr render's and fvr bench's
// under mpiexec; the session of fvr render is distributed_session, render_session.h).
#pragma once

#include "fvr/mpi/distributed.h"
#include "fvr/spectrum.h"
#include "fvr/volume.h"

namespace fvr::cli {

// Collective: rank 0's volume (`volume`, null on the other ranks) split into each rank's slab
// for a distributed spectrum of these options (rank 0 keeps its volume).
VolumeSlab split_volume(const Volume* volume, const SpectrumOptions& options);

}  // namespace fvr::cli
