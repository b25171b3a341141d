// Golden hashes (ninja's AssertHash): every event-driven preset, on its own
// seed, advanced by a fixed number of events; the hash of the engine's whole
// state (Simulation::state_hash: clock, disks, queue, observers, samples) is
// committed in tests/golden/state_hashes.txt. Any change of trajectory or of
// the observers' arithmetic changes a hash, so a refactor that claims to
// keep the bits is held to it here, across builds and commits (the
// determinism tests compare two runs of one build).
//
// When a change of trajectory is intended, regenerate the file:
//   GRAN_REGENERATE_GOLDEN=1 build/tests/golden_hash_test
// and say in the commit why the trajectories changed.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "core/edmd/simulation.h"
#include "tests/support/paper_presets.h"

namespace gran {
namespace {

constexpr std::uint64_t kEvents = 200000;  // a few hundred cycles of a 90-disk preset
const char* const kFile = GRAN_SOURCE_DIR "/tests/golden/state_hashes.txt";

std::string hex(std::uint64_t h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::map<std::string, std::string> measured() {
  std::map<std::string, std::string> out;
  for (const std::string& name : test::event_driven_preset_names()) {
    Simulation sim(test::paper_preset_config(name));
    sim.advance(1e300, kEvents);
    out[name] = hex(sim.state_hash());
  }
  return out;
}

TEST(GoldenHash, EveryPresetFollowsItsCommittedTrajectory) {
  const std::map<std::string, std::string> now = measured();
  if (std::getenv("GRAN_REGENERATE_GOLDEN") != nullptr) {
    std::ofstream out(kFile);
    out << "# Simulation::state_hash() of each event-driven preset after " << kEvents
        << " events on its own seed\n# (tests/edmd/golden_hash_test.cpp; regenerate with "
           "GRAN_REGENERATE_GOLDEN=1, and say why in the commit).\n";
    for (const auto& [name, h] : now) out << name << " " << h << "\n";
    ASSERT_TRUE(out.good()) << "cannot write " << kFile;
    GTEST_SKIP() << "regenerated " << kFile;
  }
  std::ifstream in(kFile);
  ASSERT_TRUE(in.good()) << "no " << kFile;
  std::map<std::string, std::string> committed;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string name, h;
    words >> name >> h;
    committed[name] = h;
  }
  for (const auto& [name, h] : now) {
    ASSERT_TRUE(committed.count(name)) << name << " has no committed hash";
    EXPECT_EQ(h, committed[name])
        << name << ": the trajectory (or the observers' arithmetic) changed. If that is "
        << "intended, regenerate with GRAN_REGENERATE_GOLDEN=1 build/tests/golden_hash_test "
        << "and say why in the commit.";
  }
  EXPECT_EQ(committed.size(), now.size()) << "the committed file lists presets that are gone";
}

}  // namespace
}  // namespace gran
