// Reconstruction: a volume from its projections (paper section 3, the inverse of rendering).
//
// fourier: direct Fourier reconstruction. Each image's 2-D transform is a central slice of the
//   volume's 3-D spectrum (projection-slice theorem); the slices are gridded onto the padded
//   spectrum with the kernel, weighted by their sampling density (estimated by gridding the
//   sample weights and interpolating them back, Pipe and Menon), inverse transformed once,
//   cropped and deapodised. One pass, no iterations. A tilt series about a grid axis whose
//   images' rows lie on the grid's planes across it separates: each plane is reconstructed
//   from its own rows by the same gridding in 2-D (FourierGridding).
// cg: least squares, min |A x - y|^2 + lambda |x|^2, by conjugate gradients on the normal
//   equations (A^T A + lambda) x = A^T y (CGLS), with A the Projector of the views and A^T its
//   exact adjoint, started from the fourier reconstruction and preconditioned by the inverse
//   of the views' plane density on the grid's spectrum (`precondition`); `nonnegative`
//   instead takes accelerated projected gradient steps (FISTA, x >= 0 after each).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/image.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr {

enum class ReconstructionMethod { fourier, cg };
std::string to_string(ReconstructionMethod m);  // "fourier", "cg"

// How the fourier pass grids the images. automatic: plane by plane in 2-D when every view turns
// about one axis of the grid (view directions perpendicular to it, the images' up along it),
// with the pixel spacing equal to the voxel spacing along it and the rows' centres on voxel
// centres (then row b of every image is the projection of one plane only, and no kernel is
// needed along the axis); otherwise, and always with `volume`, in the 3-D spectrum.
enum class FourierGridding { automatic, volume };
std::string to_string(FourierGridding g);  // "auto", "3d"
// Inverse of to_string; throws fvr::UsageError for another name.
FourierGridding parse_fourier_gridding(const std::string& name);

struct ReconstructionOptions {
  ReconstructionMethod method = ReconstructionMethod::cg;
  int iterations = 30;       // cg
  double tikhonov = 0;       // cg: lambda >= 0
  bool nonnegative = false;  // cg: projected steps
  // cg without nonnegative: conjugate gradients preconditioned by the inverse of the views'
  // plane density on the grid's spectrum (the same solution in fewer iterations); false: plain
  // CGLS
  bool precondition = true;
  SpectrumOptions spectrum;  // kernel, precision, tolerance, threads, memory limit
  FourierGridding gridding = FourierGridding::automatic;  // fourier (and cg's start)
  // None, or one per view (a disabled one: no CTF). cg: A projects each view through its CTF,
  // and the iterations start from the fourier pass. fourier: Wiener-filtered through the CTFs
  // (docs/cryo-em.md), always on the 3-D spectrum.
  std::vector<Ctf> ctfs;
  // fourier with CTFs: the images' spectral signal-to-noise ratio S / N (> 0, the same at every
  // frequency) for the Wiener term, or 0: the term per frequency shell from the Fourier shell
  // correlation of two half-sets (the even and the odd views)
  double wiener_snr = 0;
  // cg: called after each iteration with its number (1, 2, ...) and the relative residual
  // |A x - y| / |y|.
  std::function<void(int iteration, double residual)> progress;
};

struct ReconstructionReport {
  std::vector<double> residuals;  // |A x - y| / |y| after each iteration (cg)
  int iterations = 0;
  bool preconditioned = false;  // cg: with the plane-density preconditioner
  Settings settings;
  // The fourier pass: the grid axis it went plane by plane about, or -1 (the 3-D spectrum)
  int tilt_axis = -1;
  // fourier with CTFs and the term from half-sets: their Fourier shell correlation, shell i at
  // |k| = i fsc_step (cycles per world unit; one step of the largest image's transform)
  std::vector<double> fsc;
  double fsc_step = 0;
};

// Throws fvr::UsageError when the images and views disagree in number or size or the options
// are out of range, fvr::Error for non-finite pixels or a grid too large for memory.
Volume reconstruct(const VolumeGeometry& grid, const std::vector<View>& views,
                   const std::vector<Image>& images, const ReconstructionOptions& options = {},
                   ReconstructionReport* report = nullptr);

}  // namespace fvr
