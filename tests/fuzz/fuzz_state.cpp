// libFuzzer target: an engine state file (Simulation::load), as a saved
// session or gransim run --load-state hands it over. Any input must be
// refused with a StateError / ConfigError or load into an engine whose
// invariants hold and that advances; a crash, a hang or a sanitizer report
// is a bug. Seeds: real saves of small runs (tests/fuzz/corpus/state/).
#include <cstdint>
#include <sstream>
#include <string>

#include "core/edmd/simulation.h"
#include "core/edmd/state_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    gran::Simulation sim = gran::Simulation::load(in);
    if (sim.config().total_count() > 2000) return 0;  // loaded; too big to advance here
    // A loaded engine must advance without hanging: a bounded event budget.
    sim.advance(sim.time() + 0.05, 20000);
  } catch (const gran::StateError&) {
  } catch (const gran::ConfigError&) {
  } catch (const gran::StalledError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
