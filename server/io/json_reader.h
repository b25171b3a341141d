// Strict reading of JSON objects into plain structs: every key must be known,
// every value of the right type; errors name the dotted key path, the value
// and what is allowed.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/edmd/config.h"

namespace gran {

/// A problem with one field of a JSON document. field() is the dotted path.
class FieldError : public std::runtime_error {
 public:
  /// The message starts with the field (unless it already does).
  FieldError(std::string field, const std::string& message)
      : std::runtime_error(field.empty() || message.rfind(field, 0) == 0 ? message
                                                                          : field + ": " + message),
        field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// A JSON number, or null for NaN and infinities (JSON has neither): the one
/// way every body and file of granserve writes a double that may not be finite.
template <class Json = nlohmann::json>
Json json_number(double x) {
  return std::isfinite(x) ? Json(x) : Json(nullptr);
}

/// JSON nested deeper than this is refused when parsed: the deepest document
/// granserve reads (a saved session state) nests 6 levels, and the recursive
/// walks over a document (merge patch, dump) must not exhaust the stack on
/// hostile input.
inline constexpr int kMaxJsonDepth = 64;

/// Parses a request body that must be a JSON object (an empty body is {}).
/// Throws DomainError kBadInput saying where the JSON is broken.
nlohmann::json parse_json_object(const std::string& body);

/// Parses untrusted JSON text. Throws FieldError("", what + ": ...") saying
/// why: not valid JSON (with the parser's position), a number a double cannot
/// hold (1e999, a 400-digit integer), or nesting deeper than kMaxJsonDepth.
nlohmann::json parse_json_text(const std::string& text, const std::string& what);

/// Joins a parent path and a key: ("box", "width") -> "box.width".
std::string join_path(const std::string& parent, const std::string& key);

/// Short printable form of a JSON value for error messages.
std::string show_json(const nlohmann::json& value);

/// Reads one JSON object. Each getter leaves `out` untouched when the key is
/// absent (the struct default stays). finish() throws on any key no getter
/// asked for.
class ObjectReader {
 public:
  ObjectReader(const nlohmann::json& object, std::string path);

  const std::string& path() const { return path_; }
  bool has(const char* key) const;
  const nlohmann::json* get(const char* key);  ///< marks the key known

  void number(const char* key, double& out);
  void integer(const char* key, int& out, long long lo, long long hi);
  void unsigned_integer(const char* key, std::uint64_t& out);
  void boolean(const char* key, bool& out);
  void string(const char* key, std::string& out);
  /// A string that must be one of `choices`; returns its index, or -1 if absent.
  int choice(const char* key, std::initializer_list<const char*> choices);
  int choice(const char* key, const std::vector<const char*>& choices);
  /// A string that must name a value of an enum's table (core/edmd/config.h,
  /// Named); `out` takes it, and stays as it was when the key is absent.
  template <class E, std::size_t N>
  void choice(const char* key, const Named<E> (&table)[N], E& out) {
    std::vector<const char*> names;
    for (const Named<E>& n : table) names.push_back(n.name);
    const int k = choice(key, names);
    if (k >= 0) out = table[k].value;
  }
  /// Marks keys as known without reading them (metadata); finish() does not
  /// list them among the keys "allowed here".
  void ignore(std::initializer_list<const char*> keys);
  void ignore(const std::vector<std::string>& keys);

  /// Throws FieldError naming the first unknown key.
  void finish() const;

 private:
  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> known_;
  std::set<std::string> ignored_;  ///< known but not named in "allowed here" (metadata)
};

}  // namespace gran
