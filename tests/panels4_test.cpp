// The paper's panels4 presets (Fig. panels4): occupation of the two
// compartments over a few thousand driving cycles.
//
// Only panel A (wide box, R = 5.8: "nearly equidistributed") is a test. The
// paper's panel D (R = 39: "localized in one compartment") is NOT reproduced
// by the engine with the presets as they stand (elastic base): see
// docs/engine.md, "panels4 check", for the gransim command and the numbers.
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

}  // namespace
}  // namespace gran
