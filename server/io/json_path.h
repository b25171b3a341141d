// `--set key.path=value` assignments into a JSON document: dotted paths into
// objects, list items by index (species.1.mass).
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace gran {

/// Parses the value of an assignment: JSON if it parses (numbers, true,
/// false, null, quoted strings, objects, lists), else the raw text as a string.
nlohmann::json parse_assigned_value(std::string_view text);

/// Applies "a.b.2.c=value" to `doc`. Missing object keys are created (the
/// config reader later rejects unknown ones); list indices must exist.
/// Throws FieldError naming the path on a malformed assignment.
void apply_assignment(nlohmann::json& doc, std::string_view assignment);

/// Sets `value` at dotted `path` in `doc`, as apply_assignment does.
void set_at_path(nlohmann::json& doc, const std::string& path, nlohmann::json value);

}  // namespace gran
