#include "tests/support/paper_presets.h"

#include <nlohmann/json.hpp>

#include "server/io/config_json.h"
#include "server/io/presets.h"

namespace gran::test {

std::vector<std::string> event_driven_preset_names() {
  const PresetStore store(default_presets_dir());
  std::vector<std::string> names;
  for (const std::string& name : store.names()) {
    if (store.load(name).value("model", "") == "edmd") names.push_back(name);
  }
  return names;
}

SimConfig paper_preset_config(const std::string& name) {
  const PresetStore store(default_presets_dir());
  return sim_config_from_json(store.load(name));
}

}  // namespace gran::test
