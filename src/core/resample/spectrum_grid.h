// The stored half spectrum and the per-precision machinery shared by spectrum.cpp (building
// it), the quadrature and the lattice (resampling it). Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/image.h"
#include "fvr/kernel.h"
#include "fvr/memory.h"
#include "fvr/projection.h"
#include "fvr/settings.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "resample/transform_plan.h"
#include "util/fft.h"

namespace fvr::detail {

// The volume's largest side (world units).
inline double largest_side(const VolumeGeometry& geom) {
  double side = 0;
  for (int a = 0; a < 3; ++a)
    side = std::max(side, static_cast<double>(geom.size[a]) * geom.spacing[a]);
  return side;
}

// The memory a view needs is beyond the limit: an fvr::Error for the user, kept apart so that
// the ranks of a distributed spectrum agree on its kind.
class MemoryError : public Error {
 public:
  explicit MemoryError(const std::string& message) : Error(message) {}
};

// require_memory, throwing MemoryError.
inline void require_slice_memory(double bytes, std::size_t limit, const std::string& what) {
  try {
    require_memory(bytes, limit, what);
  } catch (const Error& e) {
    throw MemoryError(e.what());
  }
}

// Half spectrum of the padded, premultiplied volume, phase-shifted so that it is the transform
// of the volume centred on voxel c = floor(n/2):
//   G(m) = sum_n g_n exp(-2 pi i sum_a m_a (n_a - c_a) / M_a),
// stored for m_x in [-ghost, M_x/2 + ghost] (the columns outside [0, M_x/2] are Hermitian
// copies, so kernel taps never branch), all m_y in [0, M_y), all m_z in [0, M_z), x fastest.
// Energy of the half spectrum in bricks of 8^3 samples (paper section 6, energy thresholding):
// bricks whose energies, smallest first, add up to at most a fraction T of the total can be
// skipped while resampling.
struct EnergyMap {
  static constexpr long kBrick = 8;
  std::array<long, 3> bricks{};    // per axis (x over the stored half, 0..M_x/2)
  std::vector<float> energy;       // per brick, Hermitian-weighted sum of |G|^2
  std::vector<float> bound;        // per brick, max |G| over it and its 26 neighbours
  std::vector<float> sorted;       // brick energies ascending
  std::vector<double> cumulative;  // their running sums
  double total = 0;

  long brick(long mx, long my, long mz) const {
    return ((mz / kBrick) * bricks[1] + my / kBrick) * bricks[0] + mx / kBrick;
  }
  // The brick of the spectrum sample nearest index frequency kappa (kappa.x >= 0) on a grid of
  // `padded` samples per axis.
  long brick_at(Vec3 kappa, const std::array<long, 3>& padded) const {
    const long bx = std::lround(kappa.x * padded[0]);
    long by = std::lround(kappa.y * padded[1]), bz = std::lround(kappa.z * padded[2]);
    by = by < 0 ? by + padded[1] : (by >= padded[1] ? by - padded[1] : by);
    bz = bz < 0 ? bz + padded[2] : (bz >= padded[2] ? bz - padded[2] : bz);
    return brick(std::min(bx, padded[0] / 2), by, bz);
  }
  // Largest brick energy e such that all bricks with energy <= e hold <= fraction of the total.
  float level(double fraction) const;
};

// Buffers of one view's slice, reused across views: allocating them per view costs page faults
// (about 10 us a page). A pool, not one per thread: threads that render once in a while (the
// viewer's sessions) must not each keep a large slice's buffers alive.
template <typename T>
struct Workspace {
  FftwArray<std::complex<T>> slice;
  FftwArray<T> plane;
  void reserve(std::size_t complex_count, std::size_t real_count) {
    if (slice.size() < complex_count) slice = FftwArray<std::complex<T>>(complex_count);
    if (plane.size() < real_count) plane = FftwArray<T>(real_count);
  }
  std::size_t bytes() const {
    return slice.size() * sizeof(std::complex<T>) + plane.size() * sizeof(T);
  }
};

template <typename T>
class WorkspacePool {
 public:
  // Kept for reuse: at most this many, each at most this large (a 2048^2 slice in float).
  static constexpr std::size_t kKeep = 2;
  static constexpr std::size_t kKeepBytes = std::size_t{64} << 20;

  // A workspace on loan; goes back to the pool (or is freed) when the lease ends.
  class Lease {
   public:
    Lease(WorkspacePool& pool, std::unique_ptr<Workspace<T>> w) : pool_(pool), w_(std::move(w)) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { pool_.give(std::move(w_)); }
    Workspace<T>* operator->() const { return w_.get(); }

   private:
    WorkspacePool& pool_;
    std::unique_ptr<Workspace<T>> w_;
  };

  Lease take() {
    std::lock_guard l(m_);
    if (free_.empty()) return Lease(*this, std::make_unique<Workspace<T>>());
    auto w = std::move(free_.back());
    free_.pop_back();
    return Lease(*this, std::move(w));
  }

 private:
  void give(std::unique_ptr<Workspace<T>> w) {
    if (!w || w->bytes() > kKeepBytes) return;
    std::lock_guard l(m_);
    if (free_.size() < kKeep) free_.push_back(std::move(w));
  }
  std::mutex m_;
  std::vector<std::unique_ptr<Workspace<T>>> free_;
};

template <typename T>
struct SpectrumGrid {
  std::array<long, 3> n{};       // volume size
  std::array<long, 3> padded{};  // M
  std::array<long, 3> centre{};  // c
  long ghost = 0;                // Hermitian copies left and right of [0, M_x/2]
  long tail = 0;  // zero columns after the right ghosts, for the vector loads' unused lanes
  long row = 0;   // complex elements per stored row: M_x/2 + 1 + 2 ghost + tail
  // A slab of a grid distributed over processes along m_z (src/mpi): the planes z_first ..
  // z_first + z_stored - 1 (mod M_z) are stored, the last width - 1 of them copies of the next
  // slabs' first planes, and the samples whose first z tap lies in [z_first, z_first + owned)
  // are this slab's (the others are resampled elsewhere). A whole grid: 0, M_z, M_z.
  long z_first = 0, z_stored = 0, owned = 0;
  HugeArray<std::complex<T>> data;

  // Element (m_x, m_y, stored plane s); m_x may be in [-ghost, M_x/2 + ghost], m_y in range,
  // s in [0, z_stored) (m_z itself for a whole grid).
  std::complex<T>* at(long mx, long my, long s) const {
    return data.data() + (s * padded[1] + my) * row + ghost + mx;
  }
  bool slab() const { return owned < padded[2]; }

  // Brick energies, computed on first use.
  mutable std::once_flag energy_once;
  mutable EnergyMap energy;
  const EnergyMap& energy_map() const;

  mutable WorkspacePool<T> workspaces;
};

// The Hartley path (paper section 5.1): the true 3-D discrete Hartley transform (cas kernel) of
// the padded, premultiplied volume, centred on voxel c like SpectrumGrid, all M_x columns plus
// a periodic tail of `tail` columns so vector loads never wrap; x fastest.
template <typename T>
struct HartleyGrid {
  std::array<long, 3> n{}, padded{}, centre{};
  static constexpr long kTail = 16;
  long tail = kTail;
  long row = 0;  // M_x + tail
  HugeArray<T> data;
  T* at(long mx, long my, long mz) const { return data.data() + (mz * padded[1] + my) * row + mx; }

  mutable WorkspacePool<T> workspaces;  // a view's plane and its transform
};

// Writes the voxels `data` (of a volume of geometry `vol`, x fastest) divided by the kernel's
// spatial response into rows row(y, z) of a grid of padded size (the caller zeroes the padding).
// A slab of the volume: `data` holds its planes z_first .. z_first + z_count - 1 (-1: to the
// last), and row() is asked for those z.
template <typename T, typename S>
void premultiply(const VolumeGeometry& vol, const S* data, const Kernel& kernel,
                 const std::array<long, 3>& padded, const std::array<long, 3>& centre, int threads,
                 const std::function<T*(long y, long z)>& row, bool premultiply_on = true,
                 long z_first = 0, long z_count = -1);

// The layout of a spectrum grid (spectrum.cpp): Hermitian ghost columns either side of
// [0, M_x/2], zero tail columns for the resampler's vector loads, the row, the padded size.
long ghost_columns(int width);
long tail_columns(int width);
long row_length(long mx, int width);
std::array<long, 3> padded_size_for(std::array<std::int64_t, 3> n, const Settings& s);

// Sets a grid's sizes for a volume of `size` and allocates its (uninitialised) data.
template <typename T>
void layout_grid(SpectrumGrid<T>& grid, const std::array<std::int64_t, 3>& size,
                 const Settings& settings);

// Fills the Hermitian ghost columns from the stored samples: G(m) = conj G(-m).
template <typename T>
void fill_ghosts(SpectrumGrid<T>& grid, int threads);

// The phase-centring ramps exp(2 pi i m c_a / M_a) per axis.
std::array<std::vector<std::complex<double>>, 3> centre_ramps(const std::array<long, 3>& padded,
                                                              const std::array<long, 3>& centre);

// The spectrum grid of the plan's volume from voxels `data` (x fastest): zero-padded,
// premultiplied, transformed, phase-centred, ghost columns filled; the options' progress and
// plan measurement (spectrum.cpp).
template <typename T, typename S>
std::unique_ptr<SpectrumGrid<T>> build_spectrum_grid(const TransformPlan& plan, const S* data,
                                                     const SpectrumOptions& options);

// The Hartley grid of the plan's volume (hartley.cpp).
template <typename T, typename S>
std::unique_ptr<HartleyGrid<T>> build_hartley(const TransformPlan& plan, const S* data);

}  // namespace fvr::detail
