#include "mpi_session.h"

#include <algorithm>
#include <cstdlib>

#include "fvr/threads.h"

namespace fvr::cli {

namespace {

bool active = false;

bool launched_by_mpi() {
  for (const char* v :
       {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "SLURM_STEP_ID"})
    if (std::getenv(v)) return true;
  return false;
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  active = true;
}

MpiSession::~MpiSession() {
  if (active) MPI_Finalize();
}

bool mpi_launched() {
  return active;
}

int mpi_rank() {
  int r = 0;
  if (active) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int mpi_size() {
  int n = 1;
  if (active) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

int mpi_default_threads() {
  const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  if (!local) local = std::getenv("SLURM_NTASKS_PER_NODE");
  const int ranks = local ? std::max(1, std::atoi(local)) : 1;
  return std::max(1, hardware_threads() / ranks);
}

}  // namespace fvr::cli
