// The distributed spectrum: FFTW-MPI's slab transform, the slabs' ghost planes and Hermitian
// ghost columns exchanged once, views resampled by every rank and reduced onto rank 0.
#include "fvr/mpi/distributed.h"

#include <fftw3-mpi.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <utility>
#include <variant>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/threads.h"
#include "resample/spectrum_grid.h"
#include "resample/taps.h"
#include "util/check.h"
#include "util/fft.h"
#include "view/quadrature/quadrature_view.h"
#include "view/view_slice.h"

namespace fvr {

using detail::SpectrumGrid;

namespace {

template <typename T>
struct FftwMpi;
template <>
struct FftwMpi<float> {
  static MPI_Datatype complex_type() { return MPI_C_FLOAT_COMPLEX; }
  static ptrdiff_t local_size(ptrdiff_t n0, ptrdiff_t n1, ptrdiff_t n2, MPI_Comm comm,
                              ptrdiff_t* local_n0, ptrdiff_t* local_0_start) {
    return fftwf_mpi_local_size_3d(n0, n1, n2, comm, local_n0, local_0_start);
  }
  static fftwf_plan r2c(ptrdiff_t n0, ptrdiff_t n1, ptrdiff_t n2, float* data, MPI_Comm comm) {
    return fftwf_mpi_plan_dft_r2c_3d(n0, n1, n2, data, reinterpret_cast<fftwf_complex*>(data), comm,
                                     FFTW_ESTIMATE);
  }
};
template <>
struct FftwMpi<double> {
  static MPI_Datatype complex_type() { return MPI_C_DOUBLE_COMPLEX; }
  static ptrdiff_t local_size(ptrdiff_t n0, ptrdiff_t n1, ptrdiff_t n2, MPI_Comm comm,
                              ptrdiff_t* local_n0, ptrdiff_t* local_0_start) {
    return fftw_mpi_local_size_3d(n0, n1, n2, comm, local_n0, local_0_start);
  }
  static fftw_plan r2c(ptrdiff_t n0, ptrdiff_t n1, ptrdiff_t n2, double* data, MPI_Comm comm) {
    return fftw_mpi_plan_dft_r2c_3d(n0, n1, n2, data, reinterpret_cast<fftw_complex*>(data), comm,
                                    FFTW_ESTIMATE);
  }
};

// FFTW's threads first (fft.cpp), then its MPI layer, once per process.
void fftw_mpi_setup() {
  static std::once_flag once;
  std::call_once(once, [] {
    detail::fftw_setup();
    fftw_mpi_init();
    fftwf_mpi_init();
  });
}

int rank_of(MPI_Comm comm) {
  int r = 0;
  MPI_Comm_rank(comm, &r);
  return r;
}
int size_of(MPI_Comm comm) {
  int n = 1;
  MPI_Comm_size(comm, &n);
  return n;
}

// How FFTW-MPI splits the padded grid's z planes over the ranks, and what each rank stores.
struct Partition {
  std::array<long, 3> padded{};
  long row = 0;                    // complex elements per stored row
  long width = 0;                  // kernel taps per axis
  std::vector<long> first, count;  // every rank's slab of planes
  long alloc = 0;                  // FFTW-MPI's complex elements for this rank
  int rank = 0;
  long z_first() const { return first[rank]; }
  long owned() const { return count[rank]; }
  long stored() const { return owned() > 0 ? owned() + width - 1 : 0; }
  long plane() const { return padded[1] * row; }
  int owner(long z) const {
    for (std::size_t q = 0; q < first.size(); ++q)
      if (z >= first[q] && z < first[q] + count[q]) return static_cast<int>(q);
    return -1;
  }
  // This rank's elements: its stored planes, or FFTW-MPI's work space where that is larger.
  std::size_t elements() const {
    return static_cast<std::size_t>(std::max(alloc, stored() * plane()));
  }
};

template <typename T>
Partition partition(MPI_Comm comm, const std::array<long, 3>& padded, const Settings& settings) {
  fftw_mpi_setup();
  Partition p;
  p.padded = padded;
  p.row = detail::row_length(padded[0], settings.width);
  p.width = settings.width;
  p.rank = rank_of(comm);
  ptrdiff_t n0 = 0, z0 = 0;
  p.alloc = static_cast<long>(
      FftwMpi<T>::local_size(padded[2], padded[1], padded[0] / 2 + 1, comm, &n0, &z0));
  const int size = size_of(comm);
  p.first.resize(size);
  p.count.resize(size);
  const long mine[2] = {static_cast<long>(z0), static_cast<long>(n0)};
  std::vector<long> all(2 * size);
  MPI_Allgather(mine, 2, MPI_LONG, all.data(), 2, MPI_LONG, comm);
  for (int q = 0; q < size; ++q) {
    p.first[q] = all[2 * q];
    p.count[q] = all[2 * q + 1];
  }
  return p;
}

Partition partition_for(MPI_Comm comm, std::array<std::int64_t, 3> size, const Settings& s) {
  const auto padded = detail::padded_size_for(size, s);
  return s.precision == Precision::single ? partition<float>(comm, padded, s)
                                          : partition<double>(comm, padded, s);
}

// Bytes a rank holds: the slab and the exchange buffers of the ghost columns.
double slab_bytes(const Partition& p, std::size_t real_bytes) {
  const double strips =
      2.0 * 2 * detail::ghost_columns(static_cast<int>(p.width)) * p.padded[1] * p.owned();
  return (static_cast<double>(p.elements()) + strips) * 2 * real_bytes;
}

// A reduction of n complex values onto rank 0, in pieces whose counts fit an int.
template <typename T>
void reduce_to_root(MPI_Comm comm, std::complex<T>* data, std::size_t n) {
  constexpr std::size_t piece = std::size_t{1} << 28;
  const bool root = rank_of(comm) == 0;
  for (std::size_t at = 0; at < n; at += piece) {
    const int k = static_cast<int>(std::min(piece, n - at));
    MPI_Reduce(root ? MPI_IN_PLACE : data + at, data + at, k, FftwMpi<T>::complex_type(), MPI_SUM,
               0, comm);
  }
}

// Fills the Hermitian ghost columns of every stored row of the owned planes: G(m) = conj G(-m),
// whose plane -m_z is usually another rank's. Each rank sends, for each of its planes, the
// columns 1 .. ghost and M_x/2 - ghost .. M_x/2 - 1 of every row (a strip) to the rank that
// owns the mirror plane.
template <typename T>
void exchange_ghost_columns(MPI_Comm comm, SpectrumGrid<T>& G, const Partition& P) {
  const long Mx = G.padded[0], My = G.padded[1], Mz = G.padded[2], g = G.ghost;
  const long strip = 2 * g * My;
  const int size = static_cast<int>(P.first.size());
  const auto mirror = [Mz](long z) { return (Mz - z) % Mz; };
  // Strips to send, grouped by destination, planes ascending within each
  std::vector<int> send_count(size, 0), recv_count(size, 0), send_at(size, 0), recv_at(size, 0);
  for (long l = 0; l < P.owned(); ++l) ++send_count[P.owner(mirror(P.z_first() + l))];
  for (int q = 0; q < size; ++q)
    for (long z = P.first[q]; z < P.first[q] + P.count[q]; ++z)
      if (P.owner(mirror(z)) == P.rank) ++recv_count[q];
  for (int q = 1; q < size; ++q) {
    send_at[q] = send_at[q - 1] + send_count[q - 1];
    recv_at[q] = recv_at[q - 1] + recv_count[q - 1];
  }
  std::vector<std::complex<T>> out, in;
  collective(comm, [&] {  // (a rank short of memory must not leave the others in the exchange)
    out.resize(static_cast<std::size_t>(P.owned() * strip));
    in.resize(static_cast<std::size_t>(P.owned() * strip));
  });
  std::vector<int> filled(size, 0);
  for (long l = 0; l < P.owned(); ++l) {
    const int q = P.owner(mirror(P.z_first() + l));
    std::complex<T>* s = out.data() + static_cast<std::size_t>(send_at[q] + filled[q]++) * strip;
    for (long y = 0; y < My; ++y, s += 2 * g) {
      const std::complex<T>* row = G.at(0, y, l);
      for (long x = 1; x <= g; ++x) {
        s[x - 1] = row[x];
        s[g + x - 1] = row[Mx / 2 - x];
      }
    }
  }
  MPI_Datatype strip_type;
  MPI_Type_contiguous(static_cast<int>(strip), FftwMpi<T>::complex_type(), &strip_type);
  MPI_Type_commit(&strip_type);
  MPI_Alltoallv(out.data(), send_count.data(), send_at.data(), strip_type, in.data(),
                recv_count.data(), recv_at.data(), strip_type, comm);
  MPI_Type_free(&strip_type);
  // The strip of each mirror plane, by the plane it mirrors
  std::vector<const std::complex<T>*> of_plane(static_cast<std::size_t>(P.owned()), nullptr);
  for (int q = 0; q < size; ++q) {
    int k = 0;
    for (long z = P.first[q]; z < P.first[q] + P.count[q]; ++z)
      if (P.owner(mirror(z)) == P.rank)
        of_plane[mirror(z) - P.z_first()] =
            in.data() + static_cast<std::size_t>(recv_at[q] + k++) * strip;
  }
  collective(comm, [&] {
    for (long l = 0; l < P.owned(); ++l) {
      FVR_CHECK(of_plane[l] != nullptr, "no mirror strip for plane " << P.z_first() + l);
      for (long y = 0; y < My; ++y) {
        const std::complex<T>* m = of_plane[l] + ((My - y) % My) * 2 * g;
        std::complex<T>* row = G.at(0, y, l);
        for (long x = 1; x <= g; ++x) {
          row[-x] = std::conj(m[x - 1]);
          row[Mx / 2 + x] = std::conj(m[g + x - 1]);
        }
      }
    }
  });
}

// The width - 1 planes after each rank's slab (mod M_z), from the ranks that own them, into
// the stored planes after the owned ones.
template <typename T>
void exchange_ghost_planes(MPI_Comm comm, SpectrumGrid<T>& G, const Partition& P) {
  const long Mz = G.padded[2];
  const int size = static_cast<int>(P.first.size());
  std::vector<int> send_count(size, 0), recv_count(size, 0), send_at(size, 0), recv_at(size, -1);
  // What this rank receives: plane (z_first + owned + h) mod M_z into ghost plane h
  collective(comm, [&] {
    if (P.owned() > 0)
      for (long h = 0; h < P.width - 1; ++h) {
        const int q = P.owner((P.z_first() + P.owned() + h) % Mz);
        if (recv_at[q] < 0) recv_at[q] = static_cast<int>(h);
        FVR_CHECK(recv_at[q] + recv_count[q] == h,
                  "ghost planes of rank " << q << " not in one run");
        ++recv_count[q];
      }
  });
  // What it sends: its planes in the other ranks' runs (one run of its planes per rank)
  for (int r = 0; r < size; ++r) {
    if (P.count[r] == 0) continue;
    for (long h = 0; h < P.width - 1; ++h) {
      const long z = (P.first[r] + P.count[r] + h) % Mz;
      if (P.owner(z) != P.rank) continue;
      if (send_count[r] == 0) send_at[r] = static_cast<int>(z - P.z_first());
      ++send_count[r];
    }
  }
  for (int q = 0; q < size; ++q)
    if (recv_at[q] < 0) recv_at[q] = 0;
  MPI_Datatype plane_type;
  MPI_Type_contiguous(static_cast<int>(P.plane()), FftwMpi<T>::complex_type(), &plane_type);
  MPI_Type_commit(&plane_type);
  // (sent from the owned planes, received into the ghost planes after them)
  std::complex<T>* owned = G.data.data();
  std::complex<T>* ghosts = owned + P.owned() * P.plane();
  MPI_Alltoallv(owned, send_count.data(), send_at.data(), plane_type, ghosts, recv_count.data(),
                recv_at.data(), plane_type, comm);
  MPI_Type_free(&plane_type);
}

template <typename T>
std::unique_ptr<SpectrumGrid<T>> build_slab(MPI_Comm comm, const VolumeSlab& slab,
                                            const detail::TransformPlan& plan, const Partition& P,
                                            const SpectrumOptions& options) {
  const Settings& settings = plan.settings;
  const Kernel& kernel = plan.kernel;
  const int threads = plan.threads;
  auto grid = std::make_unique<SpectrumGrid<T>>();
  auto& G = *grid;
  for (int a = 0; a < 3; ++a) {
    G.n[a] = static_cast<long>(slab.geometry.size[a]);
    G.centre[a] = G.n[a] / 2;
  }
  G.padded = P.padded;
  G.ghost = detail::ghost_columns(settings.width);
  G.tail = detail::tail_columns(settings.width);
  G.row = P.row;
  G.z_first = P.z_first();
  G.owned = P.owned();
  G.z_stored = P.stored();
  const long Mx = G.padded[0], My = G.padded[1], half = Mx / 2 + 1;
  const auto report = [&](const char* stage, double f) {
    if (options.progress) options.progress(stage, f);
  };

  // FFTW-MPI's in-place layout: local planes of M_y rows of 2 (M_x/2 + 1) reals
  collective(comm, [&] {
    G.data = detail::HugeArray<std::complex<T>>(std::max<std::size_t>(1, P.elements()));
  });
  T* real = reinterpret_cast<T*>(G.data.data());
  std::optional<detail::Plan<T>> transform;
  collective(comm, [&] {
    transform.emplace("the distributed 3-D transform",
                      [&] { return FftwMpi<T>::r2c(G.padded[2], My, Mx, real, comm); });
  });
  report("premultiply", 0);
  parallel_for(static_cast<std::int64_t>(P.elements()), threads,
               [&](std::int64_t a, std::int64_t b) {
                 std::fill(G.data.data() + a, G.data.data() + b, std::complex<T>(0));
               });
  detail::premultiply<T, float>(
      slab.geometry, slab.data.data(), kernel, G.padded, G.centre, threads,
      [&](long y, long z) { return real + ((z - G.z_first) * My + y) * 2 * half; },
      plan.premultiply, static_cast<long>(slab.z_first), static_cast<long>(slab.z_count));
  report("transform", 0.1);
  transform->execute(threads);
  report("transform", 0.9);

  // Rows into the grid's layout (ghost columns either side, the tail zero), last row first so
  // that no row is overwritten before it moves; then phase-centred on voxel c
  std::complex<T>* c = G.data.data();
  for (long k = P.owned() * My - 1; k >= 0; --k) {
    std::complex<T>* dst = c + k * G.row;
    std::memmove(static_cast<void*>(dst + G.ghost), c + k * half, half * sizeof(std::complex<T>));
    std::fill(dst, dst + G.ghost, std::complex<T>(0));
    std::fill(dst + G.ghost + half, dst + G.row, std::complex<T>(0));
  }
  const auto ramp = detail::centre_ramps(G.padded, G.centre);
  parallel_for(P.owned(), threads, [&](std::int64_t l0, std::int64_t l1) {
    for (long l = l0; l < l1; ++l)
      for (long y = 0; y < My; ++y) {
        const std::complex<double> ryz = ramp[1][y] * ramp[2][G.z_first + l];
        std::complex<T>* row = G.at(0, y, l);
        for (long x = 0; x < half; ++x)
          row[x] = std::complex<T>(std::complex<double>(row[x]) * ryz * ramp[0][x]);
      }
  });
  exchange_ghost_columns(comm, G, P);
  exchange_ghost_planes(comm, G, P);

  report("transform", 1);
  return grid;
}

}  // namespace

namespace {
thread_local bool agreed = false;
}  // namespace

bool spans_nodes(MPI_Comm comm) {
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int node_size = 0, size = 0;
  MPI_Comm_size(node, &node_size);
  MPI_Comm_size(comm, &size);
  MPI_Comm_free(&node);
  int apart = node_size < size, any = 0;
  MPI_Allreduce(&apart, &any, 1, MPI_INT, MPI_MAX, comm);
  return any != 0;
}

bool error_agreed() {
  return agreed;
}

void collective(MPI_Comm comm, const std::function<void()>& f) {
  enum Kind : int { none, usage, memory, error };
  agreed = false;
  int kind = none;
  std::string message;
  try {
    f();
  } catch (const detail::MemoryError& e) {
    kind = memory;
    message = e.what();
  } catch (const UsageError& e) {
    kind = usage;
    message = e.what();
  } catch (const std::bad_alloc&) {
    kind = memory;
    message = "out of memory";
  } catch (const std::exception& e) {
    kind = error;
    message = e.what();
  }
  const int size = size_of(comm), mine = kind != none ? rank_of(comm) : size;
  int first = size;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == size) return;
  int head[2] = {kind, static_cast<int>(message.size())};
  MPI_Bcast(head, 2, MPI_INT, first, comm);
  message.resize(head[1]);
  MPI_Bcast(message.data(), head[1], MPI_CHAR, first, comm);
  if (size > 1) message = "rank " + std::to_string(first) + ": " + message;
  agreed = true;
  if (head[0] == memory) throw detail::MemoryError(message);
  if (head[0] == usage) throw UsageError(message);
  throw Error(message);
}

struct DistributedSpectrum::Impl {
  MPI_Comm comm;
  int rank = 0, ranks = 1;
  detail::TransformPlan plan;  // the whole volume's (every rank the same)
  std::size_t max_bytes = 0;
  std::variant<std::unique_ptr<SpectrumGrid<float>>, std::unique_ptr<SpectrumGrid<double>>> grid;
  mutable double sent = 0;
  mutable std::size_t views = 0;
};

SlabPlanes DistributedSpectrum::planes(MPI_Comm comm, std::array<std::int64_t, 3> size,
                                       const SpectrumOptions& options) {
  Settings settings;
  detail::resolve_kernel(options, settings);
  const Partition p = partition_for(comm, size, settings);
  SlabPlanes s;
  s.z_first = std::min<std::int64_t>(p.z_first(), size[2]);
  s.z_count = std::max<std::int64_t>(
      0, std::min<std::int64_t>(p.z_first() + p.owned(), size[2]) - s.z_first);
  return s;
}

double DistributedSpectrum::estimate_bytes(MPI_Comm comm, std::array<std::int64_t, 3> size,
                                           const SpectrumOptions& options) {
  Settings settings;
  detail::resolve_kernel(options, settings);
  return slab_bytes(partition_for(comm, size, settings),
                    settings.precision == Precision::single ? 4 : 8);
}

DistributedSpectrum::DistributedSpectrum(MPI_Comm comm, const VolumeSlab& slab,
                                         const SpectrumOptions& options) {
  std::optional<detail::TransformPlan> plan;
  std::optional<Partition> part;
  // The request and the slab's memory, on every rank, before anything is allocated
  collective(comm, [&] {
    validate_geometry(slab.geometry);
    if (slab.data.size() !=
        static_cast<std::size_t>(slab.z_count * slab.geometry.size[0] * slab.geometry.size[1]))
      throw Error("the volume slab's data length does not match its planes");
    if (options.transform == Transform::hartley)
      throw UsageError("the distributed spectrum is a Fourier spectrum; not --transform hartley");
    plan.emplace(slab.geometry, options);
  });
  const Settings& settings = plan->settings;
  collective(comm, [&] {
    part = partition_for(comm, slab.geometry.size, settings);
    const SlabPlanes want = planes(comm, slab.geometry.size, options);
    if (want.z_first != slab.z_first || want.z_count != slab.z_count)
      throw Error("this rank holds volume planes " + std::to_string(slab.z_first) + " + " +
                  std::to_string(slab.z_count) + ", its slab needs " +
                  std::to_string(want.z_first) + " + " + std::to_string(want.z_count));
    require_memory(slab_bytes(*part, settings.precision == Precision::single ? 4 : 8),
                   options.memory_limit,
                   "its slab of the " + to_string(settings.precision) + " spectrum");
  });
  long bad = static_cast<long>(
      std::count_if(slab.data.begin(), slab.data.end(), [](float x) { return !std::isfinite(x); }));
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_LONG, MPI_SUM, comm);
  if (bad > 0)
    throw Error("the volume has " + std::to_string(bad) +
                " NaN or infinite voxels; replace them before rendering");

  // A communicator of its own: its collectives never meet the caller's
  MPI_Comm own;
  MPI_Comm_dup(comm, &own);
  comm = own;
  impl_ = std::unique_ptr<Impl>(
      new Impl{comm, rank_of(comm), size_of(comm), std::move(*plan), 0, {}, 0, 0});
  try {
    if (settings.precision == Precision::single)
      impl_->grid = build_slab<float>(comm, slab, impl_->plan, *part, options);
    else
      impl_->grid = build_slab<double>(comm, slab, impl_->plan, *part, options);
  } catch (...) {
    MPI_Comm_free(&impl_->comm);  // (every rank: the build's errors are collective)
    throw;
  }
  unsigned long mine = bytes(), most = 0;
  MPI_Allreduce(&mine, &most, 1, MPI_UNSIGNED_LONG, MPI_MAX, comm);
  impl_->max_bytes = most;
}

DistributedSpectrum::~DistributedSpectrum() {
  MPI_Comm_free(&impl_->comm);
}

namespace {

// The memory every rank renders under, agreed (the ranks must make the same nodes or slices):
// the request's limit, the spectrum's, or the least any rank that can tell has available now
// (0 where none can; a rank that cannot tell, available_memory() 0, does not count).
std::size_t agreed_limit(const DistributedSpectrum::Impl& I, const ProjectOptions& options) {
  if (options.memory_limit) return options.memory_limit;
  if (I.plan.memory_limit) return I.plan.memory_limit;
  constexpr unsigned long unknown = std::numeric_limits<unsigned long>::max();
  unsigned long available = available_memory();
  if (available == 0) available = unknown;
  MPI_Allreduce(MPI_IN_PLACE, &available, 1, MPI_UNSIGNED_LONG, MPI_MIN, I.comm);
  return available == unknown ? 0 : available;
}

// One view's part on this rank, summed onto rank 0 and finished there: the spectrum at the
// Gauss rule's nodes (each gathered by the slab that owns its first z tap, zero on the others),
// or the lattice's half slice (its samples likewise).
template <typename T>
struct ViewPart {
  std::size_t index = 0;
  detail::ViewNodes nodes;  // gauss
  std::vector<std::complex<T>> values;
  detail::SliceGrid s;  // lattice
  detail::Workspace<T>* work = nullptr;
  std::vector<MPI_Request> requests;

  std::complex<T>* data() { return work ? work->slice.data() : values.data(); }
  std::size_t count() const {
    return work ? static_cast<std::size_t>(s.L2) * (s.L1 / 2 + 1) : values.size();
  }
};

// Reductions of n complex values onto rank 0, in pieces whose counts fit an int: nonblocking
// (MPI_Ireduce, their requests returned) or blocking (none).
template <typename T>
std::vector<MPI_Request> start_reduce(MPI_Comm comm, std::complex<T>* data, std::size_t n,
                                      bool nonblocking) {
  if (!nonblocking) {
    reduce_to_root(comm, data, n);
    return {};
  }
  constexpr std::size_t piece = std::size_t{1} << 28;
  const bool root = rank_of(comm) == 0;
  std::vector<MPI_Request> requests;
  for (std::size_t at = 0; at < n; at += piece) {
    const int k = static_cast<int>(std::min(piece, n - at));
    requests.emplace_back();
    MPI_Ireduce(root ? MPI_IN_PLACE : data + at, data + at, k, FftwMpi<T>::complex_type(), MPI_SUM,
                0, comm, &requests.back());
  }
  return requests;
}

// This rank's part of a view under `limit` (the lattice's in `work`), its reduction started.
template <typename T>
void start_view(const DistributedSpectrum::Impl& I, const SpectrumGrid<T>& G, const View& view,
                const ProjectOptions& options, std::size_t limit, bool nonblocking,
                detail::Workspace<T>* work, ViewPart<T>& part) {
  const bool gauss = I.plan.settings.quadrature == Quadrature::gauss;
  part.work = gauss ? nullptr : work;
  collective(I.comm, [&] {
    if (gauss) {
      detail::view_values(I.plan, G, view, options, limit, part.nodes, part.values);
      return;
    }
    part.s = detail::fourier_view_slice(I.plan, G, view, options, limit);
    const std::size_t count = part.count(),
                      plane = I.rank == 0 ? static_cast<std::size_t>(part.s.L2) * part.s.L1 : 0;
    if (nonblocking)  // two views' slices at once
      detail::require_slice_memory(2.0 * (count * sizeof(std::complex<T>) + plane * sizeof(T)),
                                   limit, "two views' slices (pipelined)");
    work->reserve(count, plane);
  });
  if (!gauss) detail::resample_view_slice(I.plan, G, part.s, work->slice.data());
  part.requests = start_reduce(I.comm, part.data(), part.count(), nonblocking);
}

// The image of a view whose reduction was started (on rank 0; empty on the others), and its
// statistics on every rank.
template <typename T>
Image finish_view(const DistributedSpectrum::Impl& I, const View& view, ViewPart<T>& part,
                  ProjectStats& st) {
  MPI_Waitall(static_cast<int>(part.requests.size()), part.requests.data(), MPI_STATUSES_IGNORE);
  part.requests.clear();
  I.sent += static_cast<double>(I.ranks - 1) * part.count() * sizeof(std::complex<T>);
  ++I.views;
  Image img;
  st = ProjectStats{};
  collective(I.comm, [&] {
    if (I.rank != 0) return;
    if (part.work) {
      img = detail::finish_view(view, part.s, part.work->slice.data(), part.work->plane.data(),
                                I.plan.threads, &st);
      st.tolerance_met = !I.plan.tolerance_asked;
      return;
    }
    require_memory(
        static_cast<double>(view.width) * view.height * sizeof(float), I.plan.memory_limit,
        "the " + std::to_string(view.width) + "x" + std::to_string(view.height) + " image");
    img = Image(view.width, view.height, view.pixel_spacing);
    detail::image_from_values(part.nodes, view, detail::quadrature_budget<T>(I.plan),
                              part.values.data(), I.plan.threads, img.pixels.data());
    st.nodes = part.nodes.size();
  });
  MPI_Bcast(&st, sizeof st, MPI_BYTE, 0, I.comm);
  return img;
}

template <typename T>
Image project_one(const DistributedSpectrum::Impl& I, const SpectrumGrid<T>& G, const View& view,
                  const ProjectOptions& options, ProjectStats& st) {
  if (options.energy_threshold > 0)
    throw UsageError("energy thresholding is not offered on a distributed spectrum");
  const auto work = G.workspaces.take();
  ViewPart<T> part;
  start_view(I, G, view, options, agreed_limit(I, options), false, work.operator->(), part);
  return finish_view(I, view, part, st);
}

// A batch of views. Pipelined, view i's reduction is under way (MPI_Ireduce) while view i + 1
// is gathered, then rank 0 finishes view i (each view under half the memory limit); otherwise
// each view's reduction ends before the next view starts.
template <typename T>
void project_batch(const DistributedSpectrum::Impl& I, const SpectrumGrid<T>& G,
                   const std::vector<View>& views,
                   const std::function<void(std::size_t, Image&&, const ProjectStats&)>& sink,
                   const ProjectOptions& options, bool pipelined) {
  if (options.energy_threshold > 0)
    throw UsageError("energy thresholding is not offered on a distributed spectrum");
  std::size_t limit = agreed_limit(I, options);
  if (pipelined && I.plan.settings.quadrature == Quadrature::gauss && limit) limit /= 2;
  const auto w0 = G.workspaces.take(), w1 = G.workspaces.take();
  detail::Workspace<T>* work[2] = {w0.operator->(), w1.operator->()};
  ViewPart<T> parts[2];
  std::optional<std::size_t> pending;  // the part whose reduction is under way
  const auto finish = [&](ViewPart<T>& p) {
    ProjectStats st;
    Image img = finish_view(I, views[p.index], p, st);
    collective(I.comm, [&] {
      if (I.rank == 0) sink(p.index, std::move(img), st);
    });
  };
  try {
    for (std::size_t i = 0; i < views.size(); ++i) {
      ViewPart<T>& p = parts[pipelined ? i % 2 : 0];
      p.index = i;
      start_view(I, G, views[i], options, limit, pipelined, work[pipelined ? i % 2 : 0], p);
      if (!pipelined) {
        finish(p);
        continue;
      }
      if (pending) finish(parts[*pending]);
      pending = i % 2;
    }
    if (pending) finish(parts[*pending]);
  } catch (...) {
    // Every rank threw at the same step (collective): the reductions they all started end
    // before their buffers go
    for (ViewPart<T>& p : parts)
      if (!p.requests.empty())
        MPI_Waitall(static_cast<int>(p.requests.size()), p.requests.data(), MPI_STATUSES_IGNORE);
    throw;
  }
}

}  // namespace

Image DistributedSpectrum::project(const View& view, const ProjectOptions& options,
                                   ProjectStats* stats) const {
  ProjectStats local;
  return std::visit(
      [&](const auto& g) { return project_one(*impl_, *g, view, options, stats ? *stats : local); },
      impl_->grid);
}

void DistributedSpectrum::project(
    const std::vector<View>& views,
    const std::function<void(std::size_t, Image&&, const ProjectStats&)>& sink,
    const ProjectOptions& options, bool pipelined) const {
  std::visit([&](const auto& g) { project_batch(*impl_, *g, views, sink, options, pipelined); },
             impl_->grid);
}

int DistributedSpectrum::rank() const {
  return impl_->rank;
}
int DistributedSpectrum::ranks() const {
  return impl_->ranks;
}
const VolumeGeometry& DistributedSpectrum::geometry() const {
  return impl_->plan.geometry;
}
const Settings& DistributedSpectrum::settings() const {
  return impl_->plan.settings;
}
const Kernel& DistributedSpectrum::kernel() const {
  return impl_->plan.kernel;
}
std::array<std::int64_t, 3> DistributedSpectrum::padded_size() const {
  return std::visit(
      [](const auto& g) {
        return std::array<std::int64_t, 3>{g->padded[0], g->padded[1], g->padded[2]};
      },
      impl_->grid);
}
std::size_t DistributedSpectrum::bytes() const {
  return std::visit([](const auto& g) { return g->data.size() * sizeof(g->data[0]); }, impl_->grid);
}
std::size_t DistributedSpectrum::max_bytes() const {
  return impl_->max_bytes;
}
double DistributedSpectrum::sent_bytes() const {
  return impl_->sent;
}
std::size_t DistributedSpectrum::views_rendered() const {
  return impl_->views;
}

}  // namespace fvr
