// JSON codec of the event-driven configuration (the preset keys of
// assets/presets/*.json): strict parsing into gran::SimConfig and back.
#pragma once

#include <nlohmann/json.hpp>

#include "core/edmd/config.h"

namespace gran {

/// Parses a full or partial config (absent keys keep SimConfig's defaults)
/// and validates it. Besides the model's keys it accepts the preset metadata:
/// model, figure, panel, description, paper, caption. Throws FieldError naming the first bad key; its message
/// lists every problem found by SimConfig::validate().
SimConfig sim_config_from_json(const nlohmann::json& doc);

/// The full config, every key written (round-trips through sim_config_from_json).
nlohmann::json to_json(const SimConfig& config);

/// The drive as it acts: the printed amplitude A, the calibration scale, the
/// effective half stroke scale * A, the base's largest speed and the base's
/// restitution law. Every output that reports a drive carries this block.
nlohmann::json drive_json(const SimConfig& config);

/// Throws FieldError if config.validate() reports anything.
void throw_if_invalid(const SimConfig& config);

}  // namespace gran
