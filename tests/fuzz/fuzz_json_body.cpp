// libFuzzer target: a request body as the REST API reads it (the bounded
// parser), then as an event-driven config merged over a preset and as a
// mean-field config. Any input must end in a value or a FieldError /
// ConfigError / std::invalid_argument (the server's 400s); a crash, a hang,
// a sanitizer report or any other exception (a json::exception would be a
// 500) is a bug.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/edmd/simulation.h"
#include "server/io/errors.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/mean_field_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json doc;
  try {
    doc = gran::parse_json_object(text);
  } catch (const gran::DomainError&) {
    return 0;
  }
  // A preset-like base with the body merged over it, as POST /api/sessions.
  nlohmann::json base = gran::to_json(gran::SimConfig{});
  try {
    base.merge_patch(doc.value("config", nlohmann::json::object()));
    (void)gran::sim_config_from_json(base);
  } catch (const gran::FieldError&) {
  } catch (const gran::ConfigError&) {
  } catch (const std::invalid_argument&) {
  }
  try {
    nlohmann::json mf = doc;
    mf["model"] = "meanfield";
    (void)gran::mean_field_params_from_json(mf);
  } catch (const gran::FieldError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
