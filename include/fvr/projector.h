// Projector: the linear projection operator of a list of views, and its exact adjoint.
//
// A maps the voxel values of a grid to the pixel values of every view (view 0's W x H pixels,
// then view 1's, ...): the same map as Spectrum::project's, whose nodes (the Gauss rule's, or
// the lattice's at Settings::period) are fixed before any data is seen, so A is linear and A^T
// (Backprojection) is its exact adjoint. For tomography: the forward model of reconstruct() and
// the dot-product test.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

class Projector {
 public:
  // Throws fvr::UsageError for an unusable grid or a view of size 0. `ctfs`: none, or one per
  // view, each view's image through its CTF (the Gauss rule only; disabled ones act as none).
  // `derivative` 1 or 2: A maps the volume to its images' derivatives along their x or y axis
  // (ProjectOptions::derivative; the Gauss rule only), and adjoint() is that map's transpose.
  Projector(const VolumeGeometry& grid, std::vector<View> views,
            const SpectrumOptions& options = {}, std::vector<Ctf> ctfs = {}, int derivative = 0);
  ~Projector();
  Projector(Projector&&) noexcept;
  Projector& operator=(Projector&&) noexcept;

  std::size_t volume_size() const;  // voxels of the grid
  std::size_t stack_size() const;   // pixels of all views
  // Offset of view i's first pixel in a stack.
  std::size_t offset(std::size_t view) const;

  // stack = A volume: volume_size() voxels (x fastest) to stack_size() pixels. Throws
  // fvr::UsageError for spans of other sizes, fvr::Error for non-finite input.
  void forward(std::span<const double> volume, std::span<double> stack) const;
  void forward(std::span<const float> volume, std::span<float> stack) const;
  // volume = A^T stack.
  void adjoint(std::span<const double> stack, std::span<double> volume) const;
  void adjoint(std::span<const float> stack, std::span<float> volume) const;

  const VolumeGeometry& geometry() const;
  const std::vector<View>& views() const;
  const Settings& settings() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace fvr
