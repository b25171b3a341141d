// The paper's panels4 presets (Fig. panels4): occupation of the two
// compartments over a few thousand driving cycles.
//
// Panel A (wide box, R = 5.8: "nearly equidistributed") is a test as
// printed. The paper's panel D (R = 39: "localized in one compartment") is
// NOT reproduced by the engine with the presets as they stand: with the
// drive of paper-notes.md (triangle, base speed 4 A nu, elastic base) the
// gas is 4-5x faster than the paper's measured v_x^rms and D stays
// symmetric (docs/engine.md, "panels4 check"; docs/reproduction.md). What is
// tested instead is that the engine has the paper's clustering transition
// and its mechanism: the D geometry with the base speed cut to A nu (a
// quarter of the amplitude, R x 16; NOT the printed drive) localizes, the
// light grains first.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/simulation.h"
#include "server/config_json.h"
#include "server/presets.h"

namespace gran {
namespace {

TEST(Panels4, WideBoxAStaysNearlySymmetric) {
  const PresetStore store(default_presets_dir());
  Simulation sim(sim_config_from_json(store.load("panels4-A")));
  const double nu = sim.config().drive.frequency;
  sim.advance(500 / nu);  // transient: the initial fall and first mixing
  sim.take_samples();
  sim.advance(3500 / nu);
  const std::vector<OccupationSample> s = sim.take_samples();
  ASSERT_EQ(s.size(), 3000u);
  double mean = 0.0;
  int extreme = 0;
  for (const OccupationSample& q : s) {
    const double heavy = q.counts[0][1] + q.counts[1][1];
    const double f = q.counts[0][1] / heavy;
    mean += f;
    if (f >= 0.8 || f <= 0.2) ++extreme;  // the paper's 80 % localization threshold
  }
  mean /= s.size();
  // Symmetric: the time-averaged heavy fraction on the left is 1/2 within
  // 0.1 (30 heavy disks: one sample's binomial sd is 0.09; the mean over
  // 3000 correlated samples is far tighter), and the 80 % localization of
  // the paper's residence-time definition almost never happens.
  EXPECT_NEAR(mean, 0.5, 0.1);
  EXPECT_LT(extreme, 0.05 * s.size());
}

// Index of the first sample at which `f` reaches the side `hi` (>= 0.8) or
// (<= 0.2), or -1.
int first_localized(const std::vector<double>& f, bool hi) {
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (hi ? f[k] >= 0.8 : f[k] <= 0.2) return static_cast<int>(k);
  }
  return -1;
}

TEST(Panels4, DGeometryLocalizesLightFirstUnderAWeakerDrive) {
  const PresetStore store(default_presets_dir());
  SimConfig c = sim_config_from_json(store.load("panels4-D"));
  c.drive.amplitude *= 0.25;  // base speed 4 (A/4) nu = A nu: not the printed drive
  Simulation sim(c);
  sim.advance(5000 / c.drive.frequency);
  const std::vector<OccupationSample> s = sim.take_samples();
  ASSERT_EQ(s.size(), 5000u);
  std::vector<double> light, heavy;
  for (const OccupationSample& q : s) {
    light.push_back(q.counts[0][0] / double(q.counts[0][0] + q.counts[1][0]));
    heavy.push_back(q.counts[0][1] / double(q.counts[0][1] + q.counts[1][1]));
  }
  // Localized: over the last 2000 cycles the heavy fraction on one side
  // stays at or beyond the paper's 80 % threshold in 95 % of the samples
  // (a symmetric gas of 30 independent disks reaches 80 % in about 1e-3 of
  // its samples: binomial tail).
  double tail_mean = 0.0;
  for (std::size_t k = 3000; k < s.size(); ++k) tail_mean += heavy[k];
  tail_mean /= 2000.0;
  const bool left = tail_mean > 0.5;
  int beyond = 0;
  for (std::size_t k = 3000; k < s.size(); ++k) {
    if (left ? heavy[k] >= 0.8 : heavy[k] <= 0.2) ++beyond;
  }
  EXPECT_GE(beyond, 0.95 * 2000) << "heavy fraction on the left, last 2000 cycles: " << tail_mean;
  // The paper's mechanism: the light grains gather in the full compartment
  // first, the heavy ones follow (in this run by several hundred cycles;
  // asserted only as an order).
  const int t_light = first_localized(light, left), t_heavy = first_localized(heavy, left);
  ASSERT_GE(t_heavy, 0);
  ASSERT_GE(t_light, 0);
  EXPECT_LT(t_light, t_heavy);
}

}  // namespace
}  // namespace gran
