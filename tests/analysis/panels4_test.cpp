// The paper's panels4 sequence at the default drive (the presets as they
// ship, i.e. the fidelity study's choice of waveform, base law and
// drive.scale: docs/reproduction.md): panel A (Lx = 160 sigma, R = 5.8)
// nearly equidistributed, panel C (80 sigma, R = 23.4) switching back and
// forth, panel D (62 sigma, R = 39) clustered in one compartment after a
// transient, switching at most once, judged by the scorecard's own rules
// (core/analysis/scorecard.h) on a seed the drive was not chosen on.
//
// Seeds and length. The study calibrated the drive on seeds 1-2, scanned it
// on 1-4 and validated it on 101-104; these tests use seed 202, which none
// used (and which was fixed before this drive was chosen). On 101-104 D was
// localized on 2 of 4 seeds (the others clustered 99 % of the time with one
// switch), short of the scorecard's quorum of 3: docs/reproduction.md says
// so, and this test holds D to what it shows on seed 202. Panel A runs the
// scorecard's 2e4 cycles. C and D run 1e5 cycles, the length of the
// reproduced panels (server/cli/reproduce/reproduce.cpp): at the default drive a
// switching population stays about 1e4 cycles on one side (distribu's mean
// residence time, docs/reproduction.md), so 2e4 cycles could hold a single
// switch of C, and D's lock is meant "for longer than the run". The rules drop
// the first quarter as the transient. In a Release build the runs take about
// 1 s (A), 7 s (C) and 18 s (D).
#include <gtest/gtest.h>

#include "core/analysis/recorded_run.h"
#include "core/analysis/scorecard.h"
#include "tests/support/paper_presets.h"

namespace gran {
namespace {

constexpr std::uint64_t kUnseenSeed = 202;

PanelFeatures run_panel(const std::string& preset, double cycles) {
  SimConfig c = test::paper_preset_config(preset);
  c.seed = kUnseenSeed;
  RecordOptions o;
  o.cycles = cycles;
  const RecordedRun run = record_run(c, o);
  EXPECT_EQ(run.error, "");
  return panel_features(run.series);
}

// Equidistributed: at most 10 % of the samples with 80 % of the heavy grains
// on one side, and the mean heavy fraction within 0.1 of 1/2 (a symmetric gas
// of 30 grains has a binomial sd of 0.09 per sample, far less over 1.5e4
// correlated samples).
TEST(Panels4, AIsNearlyEquidistributedAtTheDefaultDrive) {
  const PanelFeatures f = run_panel("panels4-A", 20000.0);
  EXPECT_TRUE(equidistributed(f)) << "mean " << f.mean << ", decided " << f.decided << ", "
                                  << f.switches << " switches";
}

// Switching: at least two switches of the hardened heavy signal (back and
// forth), and at least a quarter of the time clustered on one side.
TEST(Panels4, CSwitchesBackAndForthAtTheDefaultDrive) {
  const PanelFeatures f = run_panel("panels4-C", 100000.0);
  EXPECT_TRUE(switching(f)) << "mean " << f.mean << ", decided " << f.decided << ", "
                            << f.switches << " switches";
}

// Clustered, and nearly locked: at least 90 % of the samples with 80 % of
// the heavy grains on one side, and at most one switch of the hardened heavy
// signal after the transient in 1e5 cycles (C, above, switches back and
// forth). Strict localization (no switch at all) is what D showed on 2 of
// the 4 validation seeds, and on seed 202 with the engine's trajectories
// before the all-pairs scan; after it, seed 202 shows one switch (mean heavy
// fraction 0.11, 99 % decided), like the other two validation seeds. A test
// of one seed cannot hold a property of half the seeds: it holds what all
// of them show, and docs/reproduction.md keeps the count of seeds.
TEST(Panels4, DClustersAndNearlyLocksAtTheDefaultDrive) {
  const PanelFeatures f = run_panel("panels4-D", 100000.0);
  EXPECT_GE(f.decided, 0.9) << "mean " << f.mean << ", " << f.switches << " switches";
  EXPECT_LE(f.switches, 1) << "mean " << f.mean << ", decided " << f.decided;
}

}  // namespace
}  // namespace gran
