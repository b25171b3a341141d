#include "server/io/api_errors.h"

#include <exception>

#include "core/edmd/simulation.h"
#include "server/io/json_reader.h"

namespace gran {

using nlohmann::json;

json error_body(int status, const std::string& message, const std::string& field) {
  json err = {{"code", status}, {"message", message}};
  err["field"] = field.empty() ? json(nullptr) : json(field);
  return {{"error", err}};
}

json parse_json_object(const std::string& body) {
  if (body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  json doc;
  try {
    doc = parse_json_text(body, "request body");
  } catch (const FieldError& e) {
    throw ApiError(400, e.what());
  }
  if (!doc.is_object()) {
    throw ApiError(400, "request body must be a JSON object, got " + show_json(doc));
  }
  return doc;
}

std::pair<int, json> current_exception_to_error() {
  try {
    throw;
  } catch (const ApiError& e) {
    return {e.status(), error_body(e.status(), e.what(), e.field())};
  } catch (const FieldError& e) {
    return {400, error_body(400, e.what(), e.field())};
  } catch (const ConfigError& e) {
    const std::string field = e.issues().empty() ? "" : e.issues().front().field;
    return {400, error_body(400, e.what(), field)};
  } catch (const std::invalid_argument& e) {
    return {400, error_body(400, e.what())};
  } catch (const std::exception& e) {
    return {500, error_body(500, std::string("internal error: ") + e.what())};
  } catch (...) {
    return {500, error_body(500, "internal error")};
  }
}

}  // namespace gran
