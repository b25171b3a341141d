// The base's restitution law (restitution.base_law) and the drive scale
// (drive.scale): core/edmd/collide.h's base_restitution and the engine under them.
#include <gtest/gtest.h>

#include <cmath>

#include "core/edmd/collide.h"
#include "core/edmd/drive.h"
#include "core/edmd/simulation.h"

namespace gran {
namespace {

TEST(BaseLaw, RestitutionOfEachLaw) {
  RestitutionDef law;  // r = 0.85
  const double v0 = 22.0;
  law.base_law = BaseLaw::kElastic;
  EXPECT_EQ(base_restitution(law, 5.0, v0), 1.0);
  law.base_law = BaseLaw::kConstant;
  law.base = 0.7;
  EXPECT_EQ(base_restitution(law, 5.0, v0), 0.7);
  law.base_law = BaseLaw::kVelocityDependent;
  // alpha = 1 - (1 - r)(|Vn|/v0)^(3/4): at v0/16, (1/16)^(3/4) = 1/8.
  EXPECT_NEAR(base_restitution(law, v0 / 16.0, v0), 1.0 - 0.15 / 8.0, 1e-15);
  EXPECT_EQ(base_restitution(law, 2.0 * v0, v0), 0.85);
  EXPECT_EQ(base_restitution(law, 0.0, v0), 1.0);
  // The paper's law on the base whatever the disks' own law is.
  law.law = RestitutionLaw::kConstant;
  EXPECT_NEAR(base_restitution(law, v0 / 16.0, v0), 1.0 - 0.15 / 8.0, 1e-15);
}

SimConfig paper_bed(BaseLaw law, double scale) {
  SimConfig c;  // Section V's mixture
  c.box.width = 40.0;  // panels4-C
  c.restitution.base_law = law;
  c.drive.scale = scale;
  c.seed = 11;
  return c;
}

// Exact bookkeeping with alpha(Vn) on the base: the injected work minus every
// loss equals the change of the energy, to round-off of the sums.
TEST(BaseLaw, VelocityDependentBaseClosesTheEnergyBudgetAndKeepsGrainsAbove) {
  Simulation sim(paper_bed(BaseLaw::kVelocityDependent, 0.4));
  for (int k = 1; k <= 10; ++k) {
    sim.advance(30.0 * k / 47.0);
    const std::vector<std::string> problems = sim.check_invariants();  // none below the base
    ASSERT_TRUE(problems.empty()) << problems.front();
  }
  const Observables o = sim.observables();
  EXPECT_GT(o.base_collisions, 1000u);
  EXPECT_NEAR(o.energy_injected - o.energy_dissipated, o.energy_now - o.energy_initial,
              1e-10 * (o.energy_injected + std::fabs(o.energy_initial)));
}

// The base dissipates under alpha(Vn): the same bed loses more per unit of
// injected work than with an elastic base (which loses only in disk-disk
// collisions), so its grains are colder.
TEST(BaseLaw, VelocityDependentBaseCoolsTheBed) {
  Simulation elastic(paper_bed(BaseLaw::kElastic, 0.4));
  Simulation lossy(paper_bed(BaseLaw::kVelocityDependent, 0.4));
  elastic.advance(2000 / 47.0);
  lossy.advance(2000 / 47.0);
  const Observables e = elastic.observables(), l = lossy.observables();
  // Means over 2000 cycles of ~90 grains: the two differ by a factor ~2
  // (measured 2.7 light, 1.4 heavy), far outside their few-% noise.
  EXPECT_LT(l.temperature[0], 0.8 * e.temperature[0]);
  EXPECT_LT(l.temperature[1], 0.9 * e.temperature[1]);
}

// Grains at rest on a slowly vibrating base: alpha -> 1 as Vn -> 0 and the
// elastic floor below v_elastic bound the events; the run never stalls and
// never sinks a grain into the base.
TEST(BaseLaw, GrainsAtRestOnAVibratingBaseNeverStallTheRun) {
  for (Waveform w : {Waveform::kTriangle, Waveform::kSine, Waveform::kNone}) {
    SCOPED_TRACE(to_string(w));
    SimConfig c;
    c.species = {{"light", 3, 6.545e-2, 0.5}};
    c.box.width = 5.0;
    c.compartments = 1;
    c.initial.temperature = 0.0;  // at rest: they fall onto the base and stay
    c.drive.waveform = w;
    c.drive.scale = 0.01;  // base speed 0.38 cm/s: far too weak to launch
    if (w == Waveform::kNone) c.drive.frequency = 0.0;
    c.restitution.base_law = BaseLaw::kVelocityDependent;
    SamplingDef s;
    s.dt = 0.1;
    Simulation sim(c, s);
    ASSERT_NO_THROW(sim.advance(4.0));
    const std::vector<std::string> problems = sim.check_invariants();
    EXPECT_TRUE(problems.empty()) << problems.front();
    // Bounded: the floor rule gives at most ~1.6e4 elastic micro-bounces per
    // second per grain (height 1e-6 sigma); 4 s x 3 grains x that is 2e5.
    EXPECT_LT(sim.events(), 400000u);
  }
}

// drive.scale multiplies the stroke and nothing else: amplitude A at scale s
// runs the same bits as amplitude s A at scale 1, while R (eq. R) is computed
// from the printed A.
TEST(DriveScale, IsTheAmplitudeTimesTheScale) {
  SimConfig scaled = paper_bed(BaseLaw::kElastic, 0.5);
  SimConfig direct = paper_bed(BaseLaw::kElastic, 1.0);
  direct.drive.amplitude = 0.5 * scaled.drive.amplitude;
  EXPECT_EQ(BaseMotion::from(scaled.drive).amplitude, BaseMotion::from(direct.drive).amplitude);
  Simulation a(scaled), b(direct);
  a.advance(200 / 47.0);
  b.advance(200 / 47.0);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_EQ(a.config().drive.amplitude, 0.2);  // the printed A is kept
}

// A live drive change keeps the scale: the new printed amplitude is scaled.
TEST(DriveScale, AppliesToLiveDriveChanges) {
  SimConfig c = paper_bed(BaseLaw::kElastic, 0.5);
  Simulation sim(c);
  sim.advance(10 / 47.0);
  sim.set_drive(0.4, 47.0);
  sim.advance(20 / 47.0);
  EXPECT_EQ(sim.config().drive.amplitude, 0.4);
  // The base now reaches 0.5 x 0.4 cm above its mean height at most.
  double top = -1.0;
  for (int k = 0; k < 200; ++k) {
    sim.advance(sim.time() + 1.0 / (47.0 * 50.0));
    top = std::max(top, sim.snapshot().base_z);
  }
  EXPECT_LE(top, 0.2 + 1e-12);
  EXPECT_GT(top, 0.2 * 0.9);  // 50 looks per period see the top within 10 %
}

}  // namespace
}  // namespace gran
