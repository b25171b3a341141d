#include "server/http/api_errors.h"

#include <exception>
#include <new>

#include "core/edmd/config.h"
#include "server/io/json_reader.h"

namespace gran {

using nlohmann::json;

json error_body(int status, const std::string& message, const std::string& field) {
  json err = {{"code", status}, {"message", message}};
  err["field"] = field.empty() ? json(nullptr) : json(field);
  return {{"error", err}};
}

int http_status(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kBadInput: return 400;
    case ErrorKind::kNotFound: return 404;
    case ErrorKind::kConflict: return 409;
    case ErrorKind::kTooMany: return 429;
    case ErrorKind::kUnavailable: return 503;
  }
  return 500;
}

std::pair<int, json> current_exception_to_error() {
  try {
    throw;
  } catch (const ApiError& e) {
    return {e.status(), error_body(e.status(), e.what(), e.field())};
  } catch (const DomainError& e) {
    const int status = http_status(e.kind());
    return {status, error_body(status, e.what(), e.field())};
  } catch (const FieldError& e) {
    return {400, error_body(400, e.what(), e.field())};
  } catch (const ConfigError& e) {
    const std::string field = e.issues().empty() ? "" : e.issues().front().field;
    return {400, error_body(400, e.what(), field)};
  } catch (const std::invalid_argument& e) {
    return {400, error_body(400, e.what())};
  } catch (const std::bad_alloc&) {
    // What a budget missed: the server stays up and says so.
    return {503, error_body(503, "out of memory for this request; retry later or ask for less")};
  } catch (const std::exception& e) {
    return {500, error_body(500, std::string("internal error: ") + e.what())};
  } catch (...) {
    return {500, error_body(500, "internal error")};
  }
}

}  // namespace gran
