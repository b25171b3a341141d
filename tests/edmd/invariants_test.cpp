// The invariant checker (core/edmd/invariants.h): it catches planted violations,
// and holds through vibrated runs of every event-driven preset of the paper.
#include "core/edmd/invariants.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/edmd/simulation.h"
#include "tests/support/paper_presets.h"

namespace gran {
namespace {

// Two disks, a one-cell grid, a heap: a hand-made engine state.
struct Planted {
  System sys;
  CellGrid grid;
  EventQueue queue;
  std::vector<EventRecord> events;
  BaseMotion base;
  std::vector<BarrierGeom> barriers;
  Planted() {
    sys.resize(2);
    sys.species_props = {{1.0, 0.5}};
    sys.kin[0] = {2.0, 2.0, 1.0, 0.0, 0.0};
    sys.kin[1] = {4.0, 2.0, -1.0, 0.0, 0.0};
    grid.build(2, 0.0, 10.0, 1, false, 0.0, 10.0, 1, false);
    grid.insert(0, 0);
    grid.insert(1, 0);
    queue.reset(2);
    events.assign(2, EventRecord{});
    for (std::uint32_t i = 0; i < 2; ++i) queue.update(i, 0.5);
  }
  EngineView view() const {
    EngineView v;
    v.sys = &sys;
    v.grid = &grid;
    v.queue = &queue;
    v.events = &events;
    v.base = &base;
    v.barriers = &barriers;
    v.t_now = 0.0;
    v.box_width = 10.0;
    v.box_height = 10.0;
    return v;
  }
};

bool mentions(const std::vector<std::string>& problems, const std::string& what) {
  for (const std::string& p : problems) {
    if (p.find(what) != std::string::npos) return true;
  }
  return false;
}

TEST(Invariants, ValidStatePasses) {
  Planted p;
  EXPECT_TRUE(check_invariants(p.view()).empty());
}

TEST(Invariants, CatchesOverlappingDisks) {
  Planted p;
  p.sys.kin[1].x = 2.9;  // centres 0.9 apart, contact distance 1
  EXPECT_TRUE(mentions(check_invariants(p.view()), "overlap"));
}

TEST(Invariants, CatchesAnEventInThePast) {
  Planted p;
  p.queue.update(0, -1.0);  // the queue keeps the events' times
  EXPECT_TRUE(mentions(check_invariants(p.view()), "in the past"));
}

TEST(Invariants, CatchesABaseContactWithoutAFiniteBaseVelocity) {
  Planted p;
  Event e;
  e.kind = EventKind::kBase;
  e.base_velocity = std::nan("");
  p.events[1] = EventRecord::of(e);
  EXPECT_TRUE(mentions(check_invariants(p.view()), "base velocity not finite"));
}

TEST(Invariants, CatchesADiskInTheWrongCellAndThroughAWall) {
  Planted p;
  p.grid.build(2, 0.0, 5.0, 2, false, 0.0, 10.0, 1, false);
  p.grid.insert(0, 1);  // centre x = 2 is in column 0
  p.grid.insert(1, 0);
  EXPECT_TRUE(mentions(check_invariants(p.view()), "outside its cell"));
  Planted q;
  q.sys.kin[0].x = 0.2;  // radius 0.5: through the left wall
  EXPECT_TRUE(mentions(check_invariants(q.view()), "left wall"));
}

TEST(Invariants, CatchesTimeGoingBackwards) {
  Planted p;
  EngineView v = p.view();
  v.t_previous_check = 1.0;
  EXPECT_TRUE(mentions(check_invariants(v), "backwards"));
}

// Every event-driven preset of the paper, vibrated for 300 cycles, checked
// every 10 cycles (and each check compares with the previous one's time).
TEST(Invariants, HoldThroughVibratedRunsOfEveryPaperPreset) {
  int checked = 0;
  for (const std::string& name : test::event_driven_preset_names()) {
    SCOPED_TRACE(name);
    Simulation sim(test::paper_preset_config(name));
    const double nu = sim.config().drive.frequency;
    for (int k = 1; k <= 30; ++k) {
      sim.advance(10.0 * k / nu);
      const std::vector<std::string> problems = sim.check_invariants();
      ASSERT_TRUE(problems.empty()) << "cycle " << 10 * k << ": " << problems.front();
    }
    EXPECT_GT(sim.events(), 1000u);
    ++checked;
  }
  EXPECT_GE(checked, 14);  // snapshot, panels4 x4, panels4-freq x4, panels4dp x4, distribu
}

// The other waveforms, a thick barrier (two corners and a flat top), three
// compartments, base restitution below 1 and the constant law.
TEST(Invariants, HoldWithEveryWaveformThickBarriersAndThreeCompartments) {
  // Not Waveform::kNone: on a static base a constant-r bed collapses and the
  // event rate per simulated second grows without bound (time still
  // advances, so no StalledError); the static base is covered by the
  // elastic tests in simulation_test.cpp.
  for (Waveform w : {Waveform::kSine, Waveform::kSawtooth}) {
    SCOPED_TRACE(to_string(w));
    SimConfig c;
    c.box.width = 40.0;
    c.compartments = 3;
    c.barrier.thickness = 0.6;
    c.drive.waveform = w;
    c.restitution.base_law = BaseLaw::kConstant;
    c.restitution.base = 0.9;
    c.restitution.law = RestitutionLaw::kConstant;
    c.restitution.r = 0.9;
    Simulation sim(c);
    for (int k = 1; k <= 30; ++k) {
      sim.advance(10.0 * k / c.drive.frequency);
      const std::vector<std::string> problems = sim.check_invariants();
      ASSERT_TRUE(problems.empty()) << "cycle " << 10 * k << ": " << problems.front();
    }
    const Observables o = sim.observables();
    EXPECT_NEAR(o.energy_injected - o.energy_dissipated, o.energy_now - o.energy_initial,
                1e-9 * (o.energy_injected + std::fabs(o.energy_initial)));
  }
}

}  // namespace
}  // namespace gran
