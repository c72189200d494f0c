// PoseProjection: views of a spectrum with the derivatives of their images with respect to
// each view's pose, for optimisation through projections (registration, refinement).
//
// A view's pose here is a rotation of the view about a pivot point (world) and a shift of its
// image's content in the image plane. The image is the Gauss rule's (the same nodes as
// Spectrum::project). Its derivative comes from the same gather that gives its values: the
// spectrum's gradient at every node (the tap weights' derivatives on the same rows), and for a
// rotation the motion of the region's edges on the volume's Nyquist faces, an integral along
// them. Nothing is differenced. docs/math.md, "Pose derivatives".
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/projection.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"

namespace fvr {

// The gradient of a scalar loss with respect to one view's pose, at the pose projected.
struct PoseGradient {
  // d loss / d omega for the rotation exp([omega]x) applied to the view (its right, up and
  // view_dir) about its pivot, omega in radians about world axes.
  Vec3 rotation;
  // d loss / d s for the image's content moved by s = (along its x axis, down its rows), in
  // world units.
  std::array<double, 2> shift{};
};

class PoseProjection {
 public:
  // Projects `views` of a Fourier spectrum (the Gauss rule), keeping what gradient() needs.
  // pivots: each view's rotation centre (world), one per view. options: filters and CTFs
  // (`ctfs`: none or one per view, as Projector's); levels, energy thresholds, lighting, phase
  // flipping and derivatives are refused (fvr::UsageError), as are Hartley spectra and the
  // lattice.
  PoseProjection(const Spectrum& spectrum, std::vector<View> views, std::vector<Vec3> pivots,
                 const ProjectOptions& options = {}, std::vector<Ctf> ctfs = {});
  ~PoseProjection();
  PoseProjection(PoseProjection&&) noexcept;
  PoseProjection& operator=(PoseProjection&&) noexcept;

  std::size_t size() const;                    // views
  std::size_t offset(std::size_t view) const;  // of view i's first pixel in the stack
  // The images: view 0's W x H pixels (row 0 the top row), then view 1's, ...
  const std::vector<double>& stack() const;
  // Each view's pose gradient of the loss whose gradient with respect to the stack is `grad`
  // (stack().size() values). Thread-safe.
  std::vector<PoseGradient> gradient(std::span<const double> grad) const;
  // Bytes held per view (the nodes' gradients), for the memory figures.
  std::size_t bytes() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace fvr
