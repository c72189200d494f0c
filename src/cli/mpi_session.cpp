#include "mpi_session.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fvr/threads.h"

namespace fvr::cli {

namespace {

bool active = false;

int env_int(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : 0;
}

// A launch of several ranks: mpiexec (Open MPI, PMI) or srun (PMIx with a step of several
// tasks). One rank, an interactive shell inside an allocation, or FVR_NO_MPI=1: no MPI.
bool launched_by_mpi() {
  if (env_int("FVR_NO_MPI") != 0) return false;
  if (env_int("OMPI_COMM_WORLD_SIZE") > 1 || env_int("PMI_SIZE") > 1) return true;
  return std::getenv("PMIX_RANK") && env_int("SLURM_STEP_NUM_TASKS") > 1;
}

// FNV-1a of the arguments, the values of the per-rank resource flags left out.
std::uint64_t arguments_hash(int argc, char** argv) {
  std::uint64_t h = 1469598103934665603ull;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--threads" || a == "--memory-limit") && i + 1 < argc) {
      ++i;
      continue;
    }
    if (a.rfind("--threads=", 0) == 0 || a.rfind("--memory-limit=", 0) == 0) continue;
    for (char c : a + '\0') h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  }
  return h;
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  active = true;
  // One distributed command needs the same arguments on every rank
  const std::uint64_t h = arguments_hash(argc, argv);
  std::uint64_t lo = h, hi = h;
  MPI_Allreduce(MPI_IN_PLACE, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
  consistent_ = lo == hi;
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
