// The observers' windows (Simulation::take_window): raw sums of one stretch
// of a run, gathered while it ran. The windows of a run add up to its
// cumulative observables; the passages of a bouncing disk are counted
// exactly; a window survives a save and a load.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "core/edmd/config.h"
#include "core/edmd/simulation.h"
#include "tests/support/bouncing_disk.h"

namespace gran {
namespace {

// A small two-compartment mixture, the paper's kind of run.
SimConfig mixture() {
  SimConfig c;
  c.species = {{"light", 12, 0.06545, 0.5}, {"heavy", 6, 0.5236, 0.5}};
  c.compartments = 2;
  c.box.width = 12.0;
  c.box.height = 20.0;
  c.barrier.height = 3.0;
  c.drive.waveform = Waveform::kTriangle;
  c.drive.scale = 1.0;
  c.seed = 5;
  return c;
}

double sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

// Over a run cut into windows, the windows' sums add up to the cumulative
// observables: the occupancy to density x looks x bin area, the kinetic
// energy to temperature x occupancy, the v_x tallies and the collisions
// exactly (whole counts), the looks to Observables::samples.
TEST(Windows, AddUpToTheWholeRun) {
  for (SamplingDef::Averages mode : {SamplingDef::Averages::kExact, SamplingDef::Averages::kLooks}) {
    SamplingDef s;
    s.averages = mode;
    Simulation sim(mixture(), s);
    std::vector<WindowTally> windows;
    for (int k = 1; k <= 6; ++k) {
      sim.advance(0.25 * k);
      windows.push_back(sim.take_window());
    }
    const Observables o = sim.observables();
    double looks = 0.0;
    for (const WindowTally& w : windows) looks += w.looks;
    // Round-off of sums of ~1e4 terms.
    EXPECT_NEAR(looks, o.samples, 1e-9 * o.samples);
    EXPECT_DOUBLE_EQ(windows.front().t0, 0.0);
    for (std::size_t k = 1; k < windows.size(); ++k) EXPECT_EQ(windows[k].t0, windows[k - 1].t1);
    const WindowTally& w0 = windows.front();
    const double area = w0.z_bin * w0.compartment_width;
    for (int c = 0; c < 2; ++c) {
      for (int a = 0; a < 2; ++a) {
        const Profiles& p = o.profiles_by_compartment[c];
        for (std::size_t b = 0; b < p.z.size(); ++b) {
          double n = 0.0, ke = 0.0;
          for (const WindowTally& w : windows) n += w.occupancy[c][a][b], ke += w.kinetic[c][a][b];
          const double whole = p.density[a][b] * o.samples * area;
          EXPECT_NEAR(n, whole, 1e-9 * (1.0 + whole)) << "compartment " << c << " bin " << b;
          EXPECT_NEAR(ke, p.temperature[a][b] * whole, 1e-9 * (1.0 + ke)) << "bin " << b;
        }
        std::vector<double> vx(o.vx[c][a].counts.size(), 0.0);
        for (const WindowTally& w : windows)
          for (std::size_t b = 0; b < vx.size(); ++b) vx[b] += w.vx[c][a].counts[b];
        EXPECT_NEAR(sum(vx), sum(o.vx[c][a].counts), 1e-9 * sum(vx));
        for (int b = a; b < 2; ++b) {
          std::uint64_t n = 0;
          for (const WindowTally& w : windows) n += w.collisions[c][a][b];
          EXPECT_EQ(n, o.collisions[c][a][b]);
        }
      }
    }
  }
}

// A window in which nothing reached a bin holds exactly 0 there, however
// much the run held before: the sums are never differences of totals.
TEST(Windows, AnEmptyBinIsExactlyZero) {
  Simulation sim(mixture());
  sim.advance(2.0);
  sim.take_window();
  sim.advance(2.02);
  const WindowTally w = sim.take_window();
  int zero = 0;
  for (const auto& comp : w.occupancy)
    for (const auto& species : comp)
      for (double x : species) {
        EXPECT_GE(x, 0.0);
        zero += x == 0.0 ? 1 : 0;
      }
  EXPECT_GT(zero, 0);  // the top of the box, unreached in 0.02 s
}

// One disk bouncing on a still elastic base (periodic in x: no side wall
// turns it): each bounce passes every bin below the apex twice, rising and
// falling, so over n bounces a bin holds 2 n passages, give or take 2 for the
// partial bounces at the ends. The observers also cut a flight where they
// bring every flight up to date (the v_x block marks, about 200 in this run):
// each such cut adds one passage to one bin, a few per bin on average.
TEST(Windows, CountTwoPassagesPerBinAndBounce) {
  SimConfig c = test::bouncing_disk();
  c.box.periodic_x = true;
  c.grid.cell_side = 2.0;  // the density's guess for one disk is wider than the box
  SamplingDef s;
  s.dt = 0.01;
  Simulation sim(c, s);
  const double r = 0.5;
  const test::Orbit orbit = test::orbit_of(sim, 2.0, r);
  const double z_max = orbit.z_max, period = orbit.period;
  const int bounces = 300;
  sim.advance(bounces * period);
  const WindowTally w = sim.take_window();
  const std::vector<double>& pass = w.passages[0][0];
  int checked = 0;
  double extra = 0.0;
  for (std::size_t b = 0; b < pass.size(); ++b) {
    const double lo = w.z_lo + b * w.z_bin, hi = lo + w.z_bin;
    if (lo < r || hi > z_max) continue;  // bins the orbit crosses whole
    EXPECT_GE(pass[b], 2.0 * bounces - 2.0) << "bin " << b;
    extra += pass[b] - 2.0 * bounces;
    ++checked;
  }
  ASSERT_GT(checked, 5);
  // The cuts: under 2 % of the passages.
  EXPECT_LT(extra / checked, 0.02 * 2.0 * bounces);
}

// A run saved after a window and loaded goes on to the same next window,
// bit for bit, as the run that was not interrupted.
TEST(Windows, SurviveASaveAndALoad) {
  Simulation a(mixture());
  a.advance(1.0);
  a.take_window();
  a.advance(1.5);
  std::stringstream state;
  a.save(state);
  Simulation b = Simulation::load(state);
  a.advance(2.5);
  b.advance(2.5);
  const WindowTally wa = a.take_window(), wb = b.take_window();
  EXPECT_EQ(wa.t0, wb.t0);
  EXPECT_EQ(wa.looks, wb.looks);
  EXPECT_EQ(wa.occupancy, wb.occupancy);
  EXPECT_EQ(wa.kinetic, wb.kinetic);
  EXPECT_EQ(wa.passages, wb.passages);
  EXPECT_EQ(wa.collisions, wb.collisions);
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

}  // namespace
}  // namespace gran
