// The paper's presets (assets/presets) for the core tests, read through
// server/io's codec so that the engine's tests run the very configs users
// run, without linking the HTTP server.
#pragma once

#include <string>
#include <vector>

#include "core/edmd/config.h"

namespace gran::test {

/// The names of the event-driven presets ("model": "edmd"), sorted.
std::vector<std::string> event_driven_preset_names();

/// The SimConfig of an event-driven preset; throws if there is none.
SimConfig paper_preset_config(const std::string& name);

}  // namespace gran::test
