#include "server/io/json_reader.h"

#include "server/io/errors.h"

#include <cmath>

namespace gran {

namespace {
struct TooDeep {};
}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& what) {
  const nlohmann::json::parser_callback_t depth_guard =
      [](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
        if (depth > kMaxJsonDepth) throw TooDeep{};
        return true;
      };
  try {
    return nlohmann::json::parse(text, depth_guard);
  } catch (const TooDeep&) {
    throw FieldError("", what + ": nested deeper than " + std::to_string(kMaxJsonDepth) +
                             " levels (the allowed depth)");
  } catch (const nlohmann::json::parse_error& e) {
    throw FieldError("", what + ": not valid JSON: " + e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    throw FieldError("", what + ": a number out of the range of a double (about 1.8e308): " +
                             e.what());
  }
}

std::string join_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string show_json(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

ObjectReader::ObjectReader(const nlohmann::json& object, std::string path)
    : object_(object), path_(std::move(path)) {
  if (!object_.is_object()) {
    throw FieldError(path_, "expected a JSON object, got " + show_json(object_));
  }
}

bool ObjectReader::has(const char* key) const { return object_.contains(key); }

const nlohmann::json* ObjectReader::get(const char* key) {
  known_.insert(key);
  auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

void ObjectReader::number(const char* key, double& out) {
  const nlohmann::json* v = get(key);
  if (!v) return;
  if (!v->is_number()) {
    throw FieldError(join_path(path_, key), "expected a number, got " + show_json(*v));
  }
  const double x = v->get<double>();
  if (!std::isfinite(x)) throw FieldError(join_path(path_, key), "expected a finite number");
  out = x;
}

void ObjectReader::integer(const char* key, int& out, long long lo, long long hi) {
  const nlohmann::json* v = get(key);
  if (!v) return;
  const std::string field = join_path(path_, key);
  long long x = 0;
  if (v->is_number_integer()) {
    x = v->get<long long>();
  } else if (v->is_number_float() && std::floor(v->get<double>()) == v->get<double>() &&
             std::fabs(v->get<double>()) < 1e15) {
    x = static_cast<long long>(v->get<double>());
  } else {
    throw FieldError(field, "expected an integer, got " + show_json(*v));
  }
  if (x < lo || x > hi) {
    throw FieldError(field, "value " + std::to_string(x) + " out of range: allowed " +
                                std::to_string(lo) + " to " + std::to_string(hi));
  }
  out = static_cast<int>(x);
}

void ObjectReader::unsigned_integer(const char* key, std::uint64_t& out) {
  const nlohmann::json* v = get(key);
  if (!v) return;
  if (!v->is_number_unsigned() && !(v->is_number_integer() && v->get<long long>() >= 0)) {
    throw FieldError(join_path(path_, key),
                     "expected an integer >= 0, got " + show_json(*v));
  }
  out = v->get<std::uint64_t>();
}

void ObjectReader::boolean(const char* key, bool& out) {
  const nlohmann::json* v = get(key);
  if (!v) return;
  if (!v->is_boolean()) {
    throw FieldError(join_path(path_, key), "expected true or false, got " + show_json(*v));
  }
  out = v->get<bool>();
}

void ObjectReader::string(const char* key, std::string& out) {
  const nlohmann::json* v = get(key);
  if (!v) return;
  if (!v->is_string()) {
    throw FieldError(join_path(path_, key), "expected a string, got " + show_json(*v));
  }
  out = v->get<std::string>();
}

int ObjectReader::choice(const char* key, std::initializer_list<const char*> choices) {
  return choice(key, std::vector<const char*>(choices));
}

int ObjectReader::choice(const char* key, const std::vector<const char*>& choices) {
  const nlohmann::json* v = get(key);
  if (!v) return -1;
  std::string allowed;
  int index = 0;
  for (const char* c : choices) {
    if (v->is_string() && v->get<std::string>() == c) return index;
    allowed += (index ? ", \"" : "\"") + std::string(c) + "\"";
    ++index;
  }
  throw FieldError(join_path(path_, key), "got " + show_json(*v) + ": allowed " + allowed);
}

void ObjectReader::ignore(std::initializer_list<const char*> keys) {
  for (const char* k : keys) ignored_.insert(k);
}

void ObjectReader::ignore(const std::vector<std::string>& keys) {
  for (const std::string& k : keys) ignored_.insert(k);
}

void ObjectReader::finish() const {
  for (auto it = object_.begin(); it != object_.end(); ++it) {
    if (!known_.count(it.key()) && !ignored_.count(it.key())) {
      std::string allowed;
      for (const std::string& k : known_) allowed += (allowed.empty() ? "" : ", ") + k;
      throw FieldError(join_path(path_, it.key()), "unknown key (allowed here: " + allowed + ")");
    }
  }
}

nlohmann::json parse_json_object(const std::string& body) {
  using nlohmann::json;
  if (body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  json doc;
  try {
    doc = parse_json_text(body, "request body");
  } catch (const FieldError& e) {
    throw DomainError(ErrorKind::kBadInput, e.what());
  }
  if (!doc.is_object()) {
    throw DomainError(ErrorKind::kBadInput,
                      "request body must be a JSON object, got " + show_json(doc));
  }
  return doc;
}

}  // namespace gran
