// RELION's STAR files of particles: the 3.1 and 3.0 forms read, the 3.1 form written and read
// back to the bit, malformed files refused with their place.
#include <gtest/gtest.h>

#include <string>

#include "fvr/error.h"
#include "fvr/io/star.h"

namespace {

using namespace fvr;

const char* kStar31 = R"(
# version 30001

data_optics

loop_
_rlnOpticsGroup #1
_rlnOpticsGroupName #2
_rlnAmplitudeContrast #3
_rlnSphericalAberration #4
_rlnVoltage #5
_rlnImagePixelSize #6
_rlnImageSize #7
_rlnImageDimensionality #8
1 opticsGroup1 0.1 2.7 300 1.25 64 2
2 opticsGroup2 0.07 2.0 200 1.25 64 2

# version 30001

data_particles

loop_
_rlnImageName #1
_rlnAngleRot #2
_rlnAngleTilt #3
_rlnAnglePsi #4
_rlnOriginXAngst #5
_rlnOriginYAngst #6
_rlnDefocusU #7
_rlnDefocusV #8
_rlnDefocusAngle #9
_rlnOpticsGroup #10
000001@stack.mrcs 30 50 10 3.5 -2.25 20000 19000 12 1
000002@other.mrcs -120.5 100 250 -1.5 4.0 15000 15500 0 2
)";

TEST(Star, ReadsRelion31AndWritesItBack) {
  const io::ParticleList list = io::parse_particles(kStar31);
  ASSERT_EQ(list.particles.size(), 2u);
  ASSERT_EQ(list.optics.size(), 2u);
  EXPECT_TRUE(list.relion31);
  const io::Particle& p = list.particles[1];
  EXPECT_EQ(p.stack, "other.mrcs");
  EXPECT_EQ(p.index, 2);
  EXPECT_EQ(p.pose.rot, -120.5);
  EXPECT_EQ(p.pose.origin_y, 4.0);
  EXPECT_EQ(p.ctf.defocus_v, 15500);
  EXPECT_EQ(list.optics_of(p).voltage, 200);
  EXPECT_EQ(list.optics_of(p).pixel_size, 1.25);
  // Written and read again: the same particles, to the last bit
  const io::ParticleList again = io::parse_particles(io::format_particles(list));
  ASSERT_EQ(again.particles.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const io::Particle &a = list.particles[i], &b = again.particles[i];
    EXPECT_EQ(a.stack, b.stack);
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.pose.rot, b.pose.rot);
    EXPECT_EQ(a.pose.tilt, b.pose.tilt);
    EXPECT_EQ(a.pose.psi, b.pose.psi);
    EXPECT_EQ(a.pose.origin_x, b.pose.origin_x);
    EXPECT_EQ(a.ctf.defocus_u, b.ctf.defocus_u);
    EXPECT_EQ(a.ctf.defocus_angle, b.ctf.defocus_angle);
    EXPECT_EQ(a.optics_group, b.optics_group);
  }
  EXPECT_EQ(again.optics[1].amplitude_contrast, 0.07);
  EXPECT_FALSE(again.optics[0].phase_flipped);
  EXPECT_EQ(io::format_particles(list).find("PhaseFlipped"), std::string::npos);
  // A phase-flipped optics group: read, written back, and its particles' CTFs flipped
  io::ParticleList flipped = list;
  flipped.optics[1].phase_flipped = true;
  const io::ParticleList read = io::parse_particles(io::format_particles(flipped));
  EXPECT_FALSE(read.optics[0].phase_flipped);
  EXPECT_TRUE(read.optics[1].phase_flipped);
  const std::vector<Ctf> ctfs = io::particle_ctfs(read, "test");
  EXPECT_FALSE(ctfs[0].phase_flipped);
  EXPECT_TRUE(ctfs[1].phase_flipped);
}

TEST(Star, ReadsRelion30WithShiftsInPixels) {
  const io::ParticleList list = io::parse_particles(R"(
data_
loop_
_rlnImageName
_rlnAngleRot
_rlnAngleTilt
_rlnAnglePsi
_rlnOriginX
_rlnOriginY
_rlnDetectorPixelSize
_rlnMagnification
_rlnVoltage
3@a.mrcs 1 2 3 2.0 -1.0 5.0 25000 200
)");
  EXPECT_FALSE(list.relion31);
  ASSERT_EQ(list.particles.size(), 1u);
  EXPECT_DOUBLE_EQ(list.optics[0].pixel_size, 2.0);  // 5 µm at 25000x
  EXPECT_DOUBLE_EQ(list.particles[0].pose.origin_x, 4.0);
  EXPECT_DOUBLE_EQ(list.particles[0].pose.origin_y, -2.0);
  EXPECT_EQ(list.optics[0].voltage, 200);
}

TEST(Star, MalformedFilesAreRefusedWithTheirPlace) {
  const auto refused = [](const std::string& text, const std::string& message) {
    try {
      io::parse_particles(text, "t.star");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  const std::string optics =
      "data_optics\nloop_\n_rlnOpticsGroup\n_rlnImagePixelSize\n_rlnImageSize\n1 1.0 64\n";
  const std::string head = optics +
                           "data_particles\nloop_\n_rlnImageName\n_rlnAngleRot\n_rlnAngleTilt\n"
                           "_rlnAnglePsi\n";
  refused(head + "0@s.mrcs 1 2 3\n", "expected N@stack");
  refused(head + "x@s.mrcs 1 2 3\n", "expected N@stack");
  refused(head + "1@ 1 2 3\n", "expected N@stack");
  refused(head + "1@s.mrcs 1 nan 3\n", "not a finite number");
  refused(head + "1@s.mrcs 1 2\n", "3 values for the 4 columns");
  refused(optics + "data_particles\nloop_\n_rlnImageName\n_rlnAngleRot\n1@s.mrcs 4\n",
          "no column _rlnAngleTilt");
  refused(head, "holds no rows");
  refused(optics + "2 1.0 128\n" + head.substr(optics.size()) + "1@s.mrcs 1 2 3\n",
          "different image or pixel sizes");
  refused(head.substr(0, head.size()) + "_rlnOpticsGroup\n1@s.mrcs 1 2 3 7\n",
          "optics group 7 is not defined");
  refused("data_a\nloop_\n_x\n1\ndata_b\nloop_\n_y\n2\n", "no data_particles block");
  EXPECT_THROW(io::read_particles("/nonexistent/p.star"), Error);
}

}  // namespace
