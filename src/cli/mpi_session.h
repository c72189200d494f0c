// The MPI session of a process launched by mpiexec or srun: MPI initialised at start and
// finalised at exit; nothing of MPI otherwise (the same binary runs on its own as before).
#pragma once

#include <mpi.h>

namespace fvr::cli {

class MpiSession {
 public:
  // Initialises MPI when the environment shows a launch by mpiexec (Open MPI, MPICH, PMIx) or
  // Slurm's srun; otherwise does nothing.
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

// Whether this process is one rank of an MPI launch (any size, 1 included).
bool mpi_launched();
int mpi_rank();
int mpi_size();
// Threads per rank by default: the cores shared by the ranks on this node.
int mpi_default_threads();

}  // namespace fvr::cli
