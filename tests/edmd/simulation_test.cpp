// System-level behaviour of the event-driven engine (core/edmd/simulation.h).
#include "core/edmd/simulation.h"

#include <gtest/gtest.h>

#include "core/edmd/predict.h"
#include "tests/support/periodic_gas.h"

#include <cmath>
#include <map>
#include <sstream>

namespace gran {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// Elastic disks under gravity on a static base, with a barrier.
SimConfig elastic_gravity_config() {
  SimConfig c;
  c.species = {{"light", 40, 6.545e-2, 0.5}, {"heavy", 20, 5.236e-1, 0.5}};
  c.box.width = 10.0;
  c.box.height = 10.0;
  c.compartments = 2;
  c.barrier.height = 3.0;
  c.restitution.law = RestitutionLaw::kConstant;
  c.restitution.r = 1.0;
  c.drive.waveform = Waveform::kNone;
  c.drive.frequency = 0.0;
  c.initial.temperature = 2000.0;
  c.seed = 3;
  return c;
}

SamplingDef every_second() {
  SamplingDef s;
  s.dt = 1.0;
  return s;
}

// Elastic periodic disks, no gravity, area fraction phi.
SimConfig periodic_config(int n, double phi) {
  SimConfig c = test::periodic_gas({{"a", n / 2, 1.0, 0.5}, {"b", n - n / 2, 3.0, 0.5}}, phi);
  c.seed = 5;
  return c;
}

// The issue asks for 1e7 events; that takes a few seconds in Release, so the
// sanitized build (about 10x slower) runs 1e6 of the same test.
TEST(Simulation, ElasticGravityStaticBaseConservesEnergy) {
  Simulation sim(elastic_gravity_config(), every_second());
  const double e0 = sim.total_energy();
  const std::uint64_t target = kSanitized ? 1000000 : 10000000;
  sim.advance(kNever, target);
  ASSERT_EQ(sim.events(), target);
  // Round-off of ~1e-16 per event accumulates as a random walk (~1e-13 after
  // 1e7 events); 1e-10 is the issue's bound and catches any real leak (a
  // missed or wrong collision changes the energy at the 1e-3 level).
  EXPECT_LT(std::fabs(sim.total_energy() - e0), 1e-10 * std::fabs(e0));
  const Observables o = sim.observables();
  EXPECT_EQ(o.energy_injected, 0.0);
  EXPECT_EQ(o.energy_dissipated, 0.0);
  EXPECT_TRUE(sim.check_invariants().empty());
}

TEST(Simulation, PeriodicElasticConservesMomentumAndEnergy) {
  Simulation sim(periodic_config(400, 0.3), every_second());
  double px0 = 0, pz0 = 0;
  sim.momentum(px0, pz0);
  const double e0 = sim.total_energy();
  sim.advance(kNever, 2000000);
  double px = 0, pz = 0;
  sim.momentum(px, pz);
  // Momentum scale: sum of |m v| ~ N sqrt(m T) ~ 400 x 1.4; each collision
  // conserves it to round-off (1e-16 relative), summed over 2e6 events.
  const double scale = 400 * std::sqrt(3.0);
  EXPECT_NEAR(px, px0, 1e-10 * scale);
  EXPECT_NEAR(pz, pz0, 1e-10 * scale);
  EXPECT_LT(std::fabs(sim.total_energy() - e0), 1e-10 * e0);
  EXPECT_TRUE(sim.check_invariants().empty());
  // Pressure is reported for the fully periodic box, and is above the ideal
  // gas value N T / A (hard disks repel).
  const Observables o = sim.observables();
  const double area = sim.config().box.width * sim.config().box.height;
  EXPECT_GT(o.pressure, e0 / area);
}

TEST(Simulation, SameSeedGivesBitIdenticalRuns) {
  SimConfig c;  // the paper's Section V defaults, vibrated, inelastic
  c.box.width = 40.0;
  Simulation a(c), b(c);
  a.advance(100 / 47.0);
  b.advance(100 / 47.0);
  EXPECT_EQ(a.events(), b.events());
  EXPECT_EQ(a.state_hash(), b.state_hash());
  c.seed = 2;
  Simulation d(c);
  d.advance(100 / 47.0);
  EXPECT_NE(a.state_hash(), d.state_hash());
}

TEST(Simulation, ChunkedAdvanceGivesTheSameBits) {
  SimConfig c;
  c.box.width = 40.0;
  Simulation a(c), b(c);
  a.advance(50 / 47.0);
  for (int k = 1; k <= 10; ++k) b.advance(5.0 * k / 47.0);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  // An event budget stops exactly there.
  Simulation e(c);
  EXPECT_EQ(e.advance(kNever, 12345), StopReason::kEventBudget);
  EXPECT_EQ(e.events(), 12345u);
}

TEST(Simulation, VibratedRunClosesTheEnergyBudget) {
  SimConfig c;
  c.box.width = 40.0;
  Simulation sim(c);
  sim.advance(300 / 47.0);
  const Observables o = sim.observables();
  EXPECT_GT(o.energy_injected, 0.0);
  EXPECT_GT(o.energy_dissipated, 0.0);
  EXPECT_GT(o.base_collisions, 0u);
  const double change = o.energy_now - o.energy_initial;
  // Exact bookkeeping: only round-off of the sums (~1e-16 x terms) remains.
  EXPECT_NEAR(o.energy_injected - o.energy_dissipated, change,
              1e-10 * (o.energy_injected + std::fabs(o.energy_initial)));
  EXPECT_TRUE(sim.check_invariants().empty());
}

TEST(Simulation, SamplesOncePerCycleWithCountsOfEveryDisk) {
  SimConfig c;
  c.box.width = 40.0;
  Simulation sim(c);
  sim.advance(10.0 / 47.0 + 1e-9);
  const auto s = sim.take_samples();
  ASSERT_EQ(s.size(), 10u);
  for (std::size_t k = 0; k < s.size(); ++k) {
    EXPECT_NEAR(s[k].cycle, k + 1.0, 1e-9);
    int total = 0;
    for (const auto& comp : s[k].counts) {
      for (int n : comp) total += n;
    }
    EXPECT_EQ(total, 90);
    EXPECT_GT(s[k].kinetic_total, 0.0);
  }
  EXPECT_TRUE(sim.take_samples().empty());
}

TEST(Simulation, DriveChangeWaitsForTheMeanHeightAndKeepsTheBaseContinuous) {
  SimConfig c;
  c.box.width = 40.0;
  c.drive.waveform = Waveform::kTriangle;  // the printed reading's wave
  c.drive.scale = 1.0;
  Simulation sim(c);
  const double t1 = 10.3 / 47.0;  // phase 0.3: the base is above z = 0
  sim.advance(t1);
  sim.set_drive(0.3, 30.0);
  // The triangle next passes z = 0 at phase 0.5: until then the old wave.
  sim.advance(10.45 / 47.0);
  const double z_before = sim.snapshot().base_z;
  EXPECT_NEAR(z_before, 0.2 * (2 - 4 * 0.45), 1e-9);
  double last = z_before;
  double t = sim.time();
  for (int k = 0; k < 200; ++k) {
    t += 1e-4;
    sim.advance(t);
    const double z = sim.snapshot().base_z;
    // Continuous: never jumps more than the faster of the old and new speeds
    // (4 A nu: 37.6 and 36 cm/s) times dt.
    EXPECT_LE(std::fabs(z - last), 4 * 0.2 * 47.0 * 1e-4 * 1.001 + 1e-12);
    last = z;
  }
  EXPECT_EQ(sim.config().drive.frequency, 30.0);
  EXPECT_TRUE(sim.check_invariants().empty());
  EXPECT_THROW(sim.set_drive(-1.0, 30.0), ConfigError);
  EXPECT_THROW(sim.set_restitution(1.5), ConfigError);
}

// The neighbour grid adapts its cell side to the density the disks see:
// small cells in a dense bed, a steady side in a stationary gas (no
// oscillation between checks), the same choices in every run of the same
// config and seed, and across a save and load.
SimConfig dense_bed_config() {
  // 300 disks in a 57 cm wide box, gently shaken: a bed a few layers deep
  // at the base (the snapshot preset's system, 3.35 times as wide and as
  // many: up to kAllPairsDisks = 200 disks the engine uses no grid at all),
  // in a box 41 cm tall whose mean spacing would give 1.4 cm cells.
  SimConfig c;
  c.species = {{"light", 200, 6.545e-2, 0.5}, {"heavy", 100, 5.236e-1, 0.5}};
  c.box.width = 57.0;
  c.box.height = 41.2;
  c.compartments = 2;
  c.barrier.height = 6.0;
  c.drive.amplitude = 0.2;
  c.drive.scale = 0.6;
  c.drive.frequency = 47.0;
  c.seed = 11;
  return c;
}

TEST(Simulation, CellSideShrinksInADenseBedAndSettlesInAUniformGas) {
  Simulation bed(dense_bed_config());
  const double first = bed.cell_side();
  EXPECT_NEAR(first, 0.5 * std::sqrt(57.0 * 41.2 / 300), 1e-9);  // the first guess
  bed.advance(600 / 47.0);
  // Disks touch in the bed: the cells come down towards the diameter.
  EXPECT_LT(bed.cell_side(), 0.75 * first);
  EXPECT_GE(bed.cell_side(), 0.5);  // never below the largest diameter
  EXPECT_TRUE(bed.check_invariants().empty());
  // A uniform elastic gas is stationary: once the side has moved to where
  // the measured cellmates meet the target (near the diameter, hard cores
  // keep pairs apart, so above the Poisson estimate), it stays, within a
  // factor 2 of the first guess.
  Simulation gas(periodic_config(400, 0.05), every_second());
  const double gas_first = gas.cell_side();
  gas.advance(kNever, 400000);
  const double settled = gas.cell_side();
  gas.advance(kNever, 800000);
  EXPECT_EQ(gas.cell_side(), settled);
  EXPECT_GT(settled, 0.5 * gas_first);
  EXPECT_LT(settled, 2.0 * gas_first);
  EXPECT_TRUE(gas.check_invariants().empty());
  // A dense gas (area fraction 0.3, 1.5 centres per diameter squared) keeps
  // cells of one diameter: the density is measured over 3 x 3 cells, so the
  // hard cores, which leave a one-diameter cell with at most one centre, do
  // not read as a vacuum (they did: the side swung between 1.1 and 2.3
  // diameters at every check, 64000 events apart here).
  Simulation dense(periodic_config(1000, 0.3), every_second());
  for (int check = 0; check < 8; ++check) {
    dense.advance(kNever, 65536);
    EXPECT_EQ(dense.cell_side(), 0.5 * (1.0 + 1e-9)) << "check " << check;
  }
  EXPECT_TRUE(dense.check_invariants().empty());
}

TEST(Simulation, AdaptedCellsGiveTheSameBitsAcrossRunsAndASaveAndLoad) {
  Simulation a(dense_bed_config()), b(dense_bed_config());
  a.advance(400 / 47.0);
  b.advance(400 / 47.0);
  ASSERT_NE(a.cell_side(), Simulation(dense_bed_config()).cell_side());  // it adapted
  EXPECT_EQ(a.state_hash(), b.state_hash());
  std::stringstream saved;
  a.save(saved);
  Simulation c = Simulation::load(saved);
  EXPECT_EQ(c.cell_side(), a.cell_side());
  EXPECT_EQ(c.state_hash(), a.state_hash());
  // Past further checks (every 65536 events) the three stay together.
  a.advance(800 / 47.0);
  c.advance(800 / 47.0);
  EXPECT_EQ(c.state_hash(), a.state_hash());
}

// Few disks (the paper's 90, a closed box): no grid, one cell, and each
// prediction tests all other disks (earliest_contact_all()). No cell
// crossing is left: every event is physical (the cells of 1.4 cm made 72 %
// of panels4-C's events crossings, docs/performance.md). A save and load
// keep the bits (the copy of the trajectories the scan reads is rebuilt
// from the state), and the invariants hold, the copy's agreement with the
// records included.
TEST(Simulation, FewDisksAreTestedAllPairsAndKeepTheirBitsAcrossASaveAndLoad) {
  SimConfig c;  // the paper's Section V defaults: 90 disks
  c.box.width = 40.0;
  c.barrier.height = 6.0;
  c.seed = 5;
  Simulation a(c), b(c);
  a.advance(600 / 47.0);
  b.advance(600 / 47.0);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  std::map<std::string, std::uint64_t> n;
  for (const auto& [kind, count] : a.observables().events_by_kind) n[kind] = count;
  EXPECT_EQ(n["cell_left"] + n["cell_right"] + n["cell_up"] + n["cell_down"], 0u);
  EXPECT_GT(n["disk_disk"], 10000u);
  EXPECT_GT(n["base"], 1000u);  // every disk's base contact predicted, not row 0's only
  EXPECT_TRUE(a.check_invariants().empty());
  std::stringstream saved;
  a.save(saved);
  Simulation d = Simulation::load(saved);
  EXPECT_EQ(d.state_hash(), a.state_hash());
  a.advance(900 / 47.0);
  d.advance(900 / 47.0);
  EXPECT_EQ(d.state_hash(), a.state_hash());
  EXPECT_TRUE(d.check_invariants().empty());
}

TEST(Simulation, AFixedCellSideIsKeptAndABadOneNamed) {
  SimConfig c = dense_bed_config();
  c.grid.cell_side = 2.0;
  Simulation fixed(c);
  fixed.advance(400 / 47.0);
  EXPECT_EQ(fixed.cell_side(), 2.0);  // not adapted
  EXPECT_TRUE(fixed.check_invariants().empty());
  for (double bad : {0.3, -1.0, 100.0, std::nan("")}) {
    c.grid.cell_side = bad;
    try {
      Simulation s(c);
      ADD_FAILURE() << "grid.cell_side = " << bad << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("grid.cell_side"), std::string::npos) << e.what();
    }
  }
}

TEST(Simulation, BadConfigNamesTheField) {
  SimConfig c;
  c.species[1].mass = -1.0;
  try {
    Simulation sim(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    ASSERT_FALSE(e.issues().empty());
    EXPECT_EQ(e.issues()[0].field, "species.1.mass");
  }
  SimConfig dense = periodic_config(400, 0.3);
  dense.box.width = 1.2;  // too narrow for three cells of periodic grid
  EXPECT_THROW(Simulation(dense, every_second()), ConfigError);
}

// Constant restitution r = 0.1 without gravity: the homogeneous cooling
// state collapses (events pile up at a finite time). The engine must say so
// with StalledError, not hang.
TEST(Simulation, InelasticCollapseThrowsStalled) {
  SimConfig c = periodic_config(200, 0.45);
  c.restitution.r = 0.1;
  Simulation sim(c, every_second());
  bool stalled = false;
  try {
    sim.advance(kNever, 50000000);
  } catch (const StalledError& e) {
    stalled = true;
    EXPECT_NE(std::string(e.what()).find("stalled"), std::string::npos);
  }
  EXPECT_TRUE(stalled) << "ran " << sim.events() << " events to t = " << sim.time();
}

}  // namespace
}  // namespace gran
