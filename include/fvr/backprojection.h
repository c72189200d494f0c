// Backprojection: the exact adjoint of the projection, accumulated view by view.
//
// Spectrum's counterpart, a plan like it: each add() takes one view's image through its 2-D
// transform and spreads it with the kernel onto the padded 3-D half spectrum; finish() inverse
// transforms once, crops to the grid and premultiplies. With the same grid, settings and views
// it is the adjoint of the linear map voxel values -> pixel values that Projector (projector.h)
// applies: <A x, y> = <x, A^T y> under the plain Euclidean inner products (docs/conventions.md).
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/image.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

class Backprojection {
 public:
  // `grid`: the volume to produce (size, spacing, origin, direction); `options` as for a
  // Spectrum of a volume of that geometry (kernel, width, oversampling, precision, period,
  // tolerance, threads, memory limit). Throws fvr::Error before allocating when the
  // accumulator would not fit in memory, fvr::UsageError for an unusable grid.
  explicit Backprojection(const VolumeGeometry& grid, const SpectrumOptions& options = {});
  ~Backprojection();
  Backprojection(Backprojection&&) noexcept;
  Backprojection& operator=(Backprojection&&) noexcept;

  // Adds A_view^T image. The image must be view.width x view.height; throws fvr::UsageError
  // otherwise, fvr::Error for non-finite pixels or a finished plan.
  // With `ctf` enabled, the adjoint of the projection through that CTF (the Gauss rule only).
  void add(const View& view, const Image& image, const Ctf& ctf = {});
  // The same from width x height doubles (row 0 at the top); fvr::UsageError for another count.
  void add(const View& view, std::span<const double> pixels, const Ctf& ctf = {});
  // Adds every view's image in turn.
  void add(const std::vector<View>& views, const std::vector<Image>& images);

  // Inverse 3-D transform, crop and premultiply: the back-projected volume. Once per plan.
  Volume finish();
  // The same in double precision (voxel_count values, x fastest).
  std::vector<double> finish_double();

  const VolumeGeometry& geometry() const;
  const Settings& settings() const;
  std::size_t views_added() const;
  std::size_t bytes() const;  // memory held by the accumulator

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace fvr
