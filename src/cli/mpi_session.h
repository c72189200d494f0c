// The MPI session of a process launched by mpiexec or srun: MPI initialised at start and
// finalised at exit; nothing of MPI otherwise (the same binary runs on its own as before).
#pragma once

#include <mpi.h>

namespace fvr::cli {

class MpiSession {
 public:
  // Initialises MPI when the environment shows a launch of several ranks by mpiexec or srun
  // (Open MPI's, PMI's or PMIx's variables; not with FVR_NO_MPI=1); otherwise does nothing, and
  // one rank runs as a plain process.
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  // Whether every rank was given the same arguments (per-rank --threads and --memory-limit
  // aside).
  bool consistent() const { return consistent_; }

 private:
  bool consistent_ = true;
};

// Whether this process is one rank of a launch of several.
bool mpi_launched();
int mpi_rank();
int mpi_size();
// Threads per rank by default: the cores shared by the ranks on this node.
int mpi_default_threads();

}  // namespace fvr::cli
