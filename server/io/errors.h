// Domain errors: what a caller asked cannot be done, said in words a user can
// act on, with the field (dotted key path or query parameter) it is about.
// Sessions, phase jobs and the codecs throw them; they know nothing of HTTP.
// The one place that maps them to HTTP statuses is
// server/http/api_errors.cpp (current_exception_to_error).
#pragma once

#include <stdexcept>
#include <string>

namespace gran {

enum class ErrorKind {
  kBadInput,     ///< the request is malformed or a value is outside its range (HTTP 400)
  kNotFound,     ///< no such session, job or preset (404)
  kConflict,     ///< not in this state: running, failed, the wrong model (409)
  kTooMany,      ///< a bound on sessions or jobs is reached (429)
  kUnavailable,  ///< busy or shutting down; retry later (503)
};

class DomainError : public std::runtime_error {
 public:
  DomainError(ErrorKind kind, const std::string& message, std::string field = "")
      : std::runtime_error(message), kind_(kind), field_(std::move(field)) {}
  ErrorKind kind() const { return kind_; }
  const std::string& field() const { return field_; }

 private:
  ErrorKind kind_;
  std::string field_;
};

}  // namespace gran
