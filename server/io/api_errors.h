// Errors of the REST API: an HTTP status, a message a user can act on and the
// field (dotted key path or query parameter) it is about. The HTTP layer turns
// them into {"error": {"code", "message", "field"}}.
#pragma once

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace gran {

class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& message, std::string field = "")
      : std::runtime_error(message), status_(status), field_(std::move(field)) {}
  int status() const { return status_; }
  const std::string& field() const { return field_; }

 private:
  int status_;
  std::string field_;
};

/// {"error": {"code": status, "message": message, "field": field or null}}.
nlohmann::json error_body(int status, const std::string& message, const std::string& field = "");

/// Parses a request body that must be a JSON object (an empty body is {}).
/// Throws ApiError 400 saying where the JSON is broken.
nlohmann::json parse_json_object(const std::string& body);

/// Converts the exception in flight (ApiError, FieldError, ConfigError,
/// std::invalid_argument, anything else) into (status, body). Call inside a
/// catch block.
std::pair<int, nlohmann::json> current_exception_to_error();

}  // namespace gran
