// libFuzzer target: an engine state file (Simulation::load), as a saved
// session or gransim run --load-state hands it over. Any input must be
// refused with a StateError / ConfigError (or the std::invalid_argument of a
// bad config value) or load into an engine whose invariants hold
// (check_invariants) and that advances, within a bounded event budget, to
// an engine whose invariants still hold; the only error allowed on the way
// is the documented StalledError, after which they hold too. A crash, a
// hang, a broken invariant (trapped) or a sanitizer report is a bug. Seeds:
// real saves of small runs (tests/fuzz/corpus/state/).
#include <cstdint>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/edmd/simulation.h"
#include "core/edmd/state_io.h"

namespace {
// A broken invariant is a finding: print what broke and trap.
void require_invariants(const gran::Simulation& sim, const char* when) {
  const std::vector<std::string> broken = sim.check_invariants();
  if (broken.empty()) return;
  std::fprintf(stderr, "fuzz_state: invariants broken %s: %s\n", when, broken.front().c_str());
  __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::optional<gran::Simulation> sim;
  try {
    sim.emplace(gran::Simulation::load(in));
  } catch (const gran::StateError&) {
    return 0;
  } catch (const gran::ConfigError&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;
  }
  if (sim->config().total_count() > 2000) return 0;  // loaded; too big to check and advance here
  require_invariants(*sim, "after the load");
  // A loaded engine must advance without hanging: a bounded event budget.
  try {
    sim->advance(sim->time() + 0.05, 20000);
  } catch (const gran::StalledError&) {
  }
  require_invariants(*sim, "after advancing");
  return 0;
}
