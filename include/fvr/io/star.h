// RELION's STAR files of particles (docs/cryo-em.md): the 3.1 form, a data_optics block of
// optics groups and a data_particles block, and the 3.0 form, one block of particles whose
// optics are their own columns and whose shifts are in pixels. A particle is its image
// (rlnImageName "N@stack.mrcs", N from 1), its pose (rlnAngleRot/Tilt/Psi, rlnOriginX/YAngst)
// and its CTF (rlnDefocusU/V/Angle, rlnPhaseShift, rlnCtfBfactor; voltage, Cs and amplitude
// contrast from its optics group).
#pragma once

#include <string>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/relion_geometry.h"

namespace fvr::io {

struct OpticsGroup {
  int number = 1;
  std::string name = "opticsGroup1";
  double pixel_size = 0;  // Å; 0: not given (the 3.0 form without detector pixel size)
  int image_size = 0;     // pixels; 0: not given (the 3.0 form)
  double voltage = 300, spherical_aberration = 2.7, amplitude_contrast = 0.1;  // kV, mm
  bool phase_flipped = false;  // rlnCtfDataArePhaseFlipped: the images carry |CTF|
};

struct ParticleCtf {
  bool present = false;                                    // the file has defocus columns
  double defocus_u = 0, defocus_v = 0, defocus_angle = 0;  // Å, Å, degrees
  double phase_shift = 0, bfactor = 0;                     // degrees, Å²
};

struct Particle {
  std::string stack;  // the image's stack file, as the STAR file names it
  int index = 0;      // its image in the stack, from 1
  RelionPose pose;    // shifts in Å
  int optics_group = 1;
  ParticleCtf ctf;
};

struct ParticleList {
  std::vector<OpticsGroup> optics;  // the 3.0 form: one group made of the first particle's
  std::vector<Particle> particles;
  bool relion31 = true;

  // The optics group of a particle (fvr::Error if the file names none such).
  const OpticsGroup& optics_of(const Particle& p) const;
};

// Each particle's CTF: its defocus, phase shift and B-factor with its optics group's voltage,
// Cs, amplitude contrast and phase flipping. fvr::Error naming `where` and the particle for one
// without defocus columns or with a value the CTF refuses.
std::vector<Ctf> particle_ctfs(const ParticleList& list, const std::string& where);

// Parses a particle STAR file. fvr::Error naming `where`, the block and the row for: no
// particles block, a missing rlnImageName or angle column, a value that is not a number, an
// image name that is not N@stack with N >= 1, an optics group that is not defined, optics
// groups of different image sizes or pixel sizes (one stack, one box).
ParticleList parse_particles(const std::string& text, const std::string& where = "STAR file");

// Reads a particle STAR file (parse_particles). fvr::Error for a missing or unreadable file.
ParticleList read_particles(const std::string& path);

// The 3.1 form of a particle list: one optics block, one particles block, every column the
// list holds (CTF columns only if every particle has them).
std::string format_particles(const ParticleList& list);

// Writes format_particles(list) to `path` atomically (never over a protected input).
void write_particles(const ParticleList& list, const std::string& path);

// Whether a path names a STAR file (.star).
bool is_star_file(const std::string& path);

}  // namespace fvr::io
