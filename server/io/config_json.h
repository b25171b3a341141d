// JSON codec of the event-driven configuration (the preset keys of
// assets/presets/*.json): strict parsing into gran::SimConfig and back.
#pragma once

#include <string>
#include <vector>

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
/// Also R two ways: R_caption, eq. R with the printed amplitude (the captions'
/// numbers), and R_effective, eq. R with the triangle-equivalent amplitude of
/// the drive as it acts (core/analysis/control_parameter.h), the one to set
/// beside the mean field's R_MF.
nlohmann::json drive_json(const SimConfig& config);

/// How the drive of a preset departs from the paper's text, one sentence
/// each (empty: it follows the text). The text leaves open whether A is half
/// or the whole stroke (drive.scale 1 or 0.5) and whether the base obeys
/// alpha(Vn); these are readings, not departures. Departures: a waveform
/// other than the triangle ("a symmetric sawtooth"), any other drive.scale
/// (a fitted number), and an amplitude other than the caption's
/// (caption.amplitude_printed in `preset`, when it has one).
std::vector<std::string> drive_departures(const SimConfig& config, const nlohmann::json& preset);

/// GET /api/schema: what a client needs to build a config without copying
/// the server's knowledge. "edmd": {"defaults" (to_json of a default
/// SimConfig), "choices" (the allowed names of each enumerated key, from the
/// Named tables of core/edmd/config.h)}; "meanfield": {"defaults"};
/// "metadata_keys": the preset keys that are not the model's
/// (preset_metadata_keys()).
nlohmann::json config_schema_json();

/// Throws FieldError if config.validate() reports anything.
void throw_if_invalid(const SimConfig& config);

}  // namespace gran
