// Errors of the REST API as HTTP sees them. ApiError carries a status the
// HTTP layer itself decides (a bad header, a missing route, a busy renderer);
// what the sessions and codecs refuse comes as a DomainError
// (server/io/errors.h), and current_exception_to_error() is the one place
// that maps every error to a status and {"error": {"code", "message", "field"}}.
#pragma once

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "server/io/errors.h"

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

/// The status of a domain error: kBadInput 400, kNotFound 404, kConflict
/// 409, kTooMany 429, kUnavailable 503.
int http_status(ErrorKind kind);

/// Converts the exception in flight (ApiError, DomainError, FieldError,
/// ConfigError, std::invalid_argument, anything else) into (status, body).
/// Call inside a catch block.
std::pair<int, nlohmann::json> current_exception_to_error();

}  // namespace gran
