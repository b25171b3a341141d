// Phase diagrams of the mean-field model on small grids: phase1 (R_MF vs
// m2/m1) has a direct crossover at m2/m1 = 1 and a band at large m2/m1 with
// Hopf and infinite-period edges; phase2 (R_MF vs N2/N) has an island.
#include "core/meanfield/phase_diagram.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gran {
namespace {

PhaseSweep phase1(int nx, int ny) {
  PhaseSweep s;
  s.axis = SweepAxis::kMassRatio;
  s.x_min = 1.0;
  s.x_max = 10.0;
  s.nx = nx;
  s.ny = ny;
  s.R_min = 0.5;
  s.R_max = 80.0;
  return s;
}

bool column_oscillates(const PhaseSweep& s, double x, double R_lo, double R_hi, int n) {
  for (int k = 0; k < n; ++k) {
    const double R = R_lo * std::pow(R_hi / R_lo, k / (n - 1.0));
    if (classify_point(s, x, R).regime == Regime::kOscillating) return true;
  }
  return false;
}

TEST(PhaseDiagram, Phase1DirectCrossoverAtEqualMassesAndABandAtLargeRatio) {
  const PhaseDiagram d = compute_phase_diagram(phase1(4, 12));  // x = 1, 4, 7, 10
  ASSERT_EQ(d.grid.size(), 48u);
  for (int iy = 0; iy < 12; ++iy) EXPECT_NE(d.grid[iy * 4 + 0].regime, Regime::kOscillating);
  int osc7 = 0;
  for (int iy = 0; iy < 12; ++iy) osc7 += d.grid[iy * 4 + 2].regime == Regime::kOscillating;
  EXPECT_GE(osc7, 2);

  // Transitions are bisected: brackets far finer than the grid (ratio 1.58).
  bool found_hopf_edge = false, found_long_edge = false, found_direct = false;
  for (const auto& t : d.transitions) {
    EXPECT_LT(t.R_hi / t.R_lo, 1.01) << "x = " << t.x;
    if (t.x == 7.0 && t.below == Regime::kSymmetric && t.above == Regime::kOscillating) {
      found_hopf_edge = true;
      EXPECT_EQ(t.onset, "hopf");
    }
    if (t.x == 7.0 && t.below == Regime::kOscillating && t.above == Regime::kAsymmetric) {
      found_long_edge = true;
      EXPECT_EQ(t.onset, "infinite-period");
      EXPECT_GT(t.period_near, 1500.0);
    }
    if (t.x == 1.0 && t.below == Regime::kSymmetric && t.above == Regime::kAsymmetric) {
      found_direct = true;
      EXPECT_EQ(t.onset, "pitchfork");
    }
  }
  EXPECT_TRUE(found_hopf_edge);
  EXPECT_TRUE(found_long_edge);
  EXPECT_TRUE(found_direct);

  // The symmetric state's stability boundary: pitchfork at m2/m1 = 1, Hopf at 7,
  // and the run-based symmetric/oscillating edge sits on the Hopf point.
  bool pitch1 = false, hopf7 = false;
  for (const auto& s : d.stability) {
    if (s.x == 1.0 && s.kind == "pitchfork") pitch1 = true;
    if (s.x == 7.0 && s.kind == "hopf") {
      hopf7 = true;
      EXPECT_GT(s.omega, 0.0);
      for (const auto& t : d.transitions) {
        if (t.x == 7.0 && t.above == Regime::kOscillating && t.below == Regime::kSymmetric) {
          EXPECT_NEAR(t.R, s.R, 0.02 * s.R);  // supercritical: no hysteresis
        }
      }
    }
  }
  EXPECT_TRUE(pitch1);
  EXPECT_TRUE(hopf7);
}

TEST(PhaseDiagram, Phase2HasAnIslandOfOscillationAtIntermediateHeavyFraction) {
  PhaseSweep s;
  s.axis = SweepAxis::kHeavyFraction;
  s.base.species[1].mass = 4.0 * s.base.species[0].mass;  // phase2: m2/m1 = 4, N = 90
  EXPECT_FALSE(column_oscillates(s, 0.02, 1.5, 10.0, 20));
  EXPECT_TRUE(column_oscillates(s, 0.15, 1.5, 10.0, 20));
  EXPECT_FALSE(column_oscillates(s, 0.6, 1.5, 10.0, 20));
}

TEST(PhaseDiagram, ParallelSweepEqualsSerialSweep) {
  PhaseSweep s = phase1(3, 5);
  s.bisection_steps = 3;
  s.threads = 1;
  const PhaseDiagram serial = compute_phase_diagram(s);
  s.threads = 2;
  const PhaseDiagram parallel = compute_phase_diagram(s);
  EXPECT_EQ(parallel.threads, 2);
  ASSERT_EQ(serial.grid.size(), parallel.grid.size());
  for (size_t k = 0; k < serial.grid.size(); ++k) {
    EXPECT_EQ(serial.grid[k].regime, parallel.grid[k].regime);
    EXPECT_EQ(serial.grid[k].period, parallel.grid[k].period);  // bitwise: runs are independent
  }
  ASSERT_EQ(serial.transitions.size(), parallel.transitions.size());
  for (size_t k = 0; k < serial.transitions.size(); ++k)
    EXPECT_EQ(serial.transitions[k].R, parallel.transitions[k].R);
}

TEST(PhaseDiagram, SweepParametersFollowTheAxis) {
  PhaseSweep s;
  s.axis = SweepAxis::kHeavyFraction;
  const MeanFieldParams p = s.at(0.25, 7.0);
  EXPECT_DOUBLE_EQ(p.species[1].count, 22.5);
  EXPECT_DOUBLE_EQ(p.species[0].count, 67.5);
  EXPECT_DOUBLE_EQ(p.R_MF, 7.0);
  s.axis = SweepAxis::kMassRatio;
  EXPECT_DOUBLE_EQ(s.at(3.0, 1.0).species[1].mass, 3.0 * s.base.species[0].mass);
}

TEST(PhaseDiagram, CountsEveryRunAndStopsWhenCancelled) {
  PhaseSweep s = phase1(2, 4);
  s.threads = 1;
  std::atomic<int> done{0};
  s.runs_done = &done;
  const PhaseDiagram d = compute_phase_diagram(s);
  EXPECT_EQ(done.load(), d.runs);  // grid points and bisection probes alike
  EXPECT_GE(d.runs, 8);            // at least the 2 x 4 grid
  std::atomic<bool> cancel{true};
  s.cancel = &cancel;
  done = 0;
  EXPECT_THROW(compute_phase_diagram(s), PhaseSweepCancelled);
  EXPECT_EQ(done.load(), 0);  // cancelled before its first run
}

TEST(PhaseDiagram, BadSweepIsRefusedByFieldName) {
  PhaseSweep s;
  s.nx = 0;
  s.R_max = 0.1;
  const auto issues = s.validate();
  bool nx = false, rmax = false;
  for (const auto& i : issues) {
    nx = nx || i.field == "sweep.nx";
    rmax = rmax || i.field == "sweep.R_max";
  }
  EXPECT_TRUE(nx);
  EXPECT_TRUE(rmax);
  EXPECT_THROW(compute_phase_diagram(s), std::invalid_argument);
}

}  // namespace
}  // namespace gran
