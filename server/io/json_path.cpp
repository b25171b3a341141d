#include "server/io/json_path.h"

#include <charconv>

#include "server/io/json_reader.h"

namespace gran {

nlohmann::json parse_assigned_value(std::string_view text) {
  // Not JSON (or not a JSON this program takes): the text itself, a string.
  try {
    return parse_json_text(std::string(text), "value");
  } catch (const FieldError&) {
    return std::string(text);
  }
}

void set_at_path(nlohmann::json& doc, const std::string& path, nlohmann::json value) {
  if (path.empty()) throw FieldError("", "empty key path in assignment");
  nlohmann::json* node = &doc;
  std::string walked;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? dot : dot - start);
    if (key.empty()) throw FieldError(path, "empty segment in key path");
    walked = join_path(walked, key);
    nlohmann::json* next = nullptr;
    if (node->is_array()) {
      std::size_t index = 0;
      const auto [end, ec] = std::from_chars(key.data(), key.data() + key.size(), index);
      if (ec != std::errc() || end != key.data() + key.size()) {
        throw FieldError(walked, "expected a list index, got \"" + key + "\"");
      }
      if (index >= node->size()) {
        throw FieldError(walked, "index " + key + " out of range: the list has " +
                                     std::to_string(node->size()) + " items");
      }
      next = &(*node)[index];
    } else if (node->is_object() || node->is_null()) {
      next = &(*node)[key];
    } else {
      throw FieldError(walked, "cannot set a key inside the value " + show_json(*node));
    }
    if (dot == std::string::npos) {
      *next = std::move(value);
      return;
    }
    node = next;
    start = dot + 1;
  }
}

void apply_assignment(nlohmann::json& doc, std::string_view assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw FieldError("", "expected key.path=value, got \"" + std::string(assignment) + "\"");
  }
  set_at_path(doc, std::string(assignment.substr(0, eq)),
              parse_assigned_value(assignment.substr(eq + 1)));
}

}  // namespace gran
