#include "server/http/http_query.h"

#include <string>
#include <vector>

#include <httplib.h>

namespace gran {

namespace {

/// The decoded keys of the URL's query, in order (empty keys skipped).
std::vector<std::string> url_query_keys(const httplib::Request& req) {
  std::vector<std::string> keys;
  const std::string& target = req.target;
  const std::size_t q = target.find('?');
  if (q == std::string::npos) return keys;
  std::size_t start = q + 1;
  while (start <= target.size()) {
    std::size_t end = target.find('&', start);
    if (end == std::string::npos) end = target.size();
    const std::string item = target.substr(start, end - start);
    const std::string key = item.substr(0, item.find('='));
    if (!key.empty()) keys.push_back(httplib::detail::decode_url(key, true));
    start = end + 1;
  }
  return keys;
}

}  // namespace

void check_query(const httplib::Request& req, std::initializer_list<const char*> allowed) {
  check_query(req, std::vector<std::string>(allowed.begin(), allowed.end()));
}

void check_query(const httplib::Request& req, const std::vector<std::string>& allowed) {
  for (const std::string& key : url_query_keys(req)) {
    // "_" is a cache-buster; "token" was checked, and taken, by the access
    // policy before any route (access_policy.h).
    if (key == "_" || key == "token") continue;
    bool known = false;
    for (const std::string& a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw ApiError(400, "unknown query parameter \"" + key + "\": allowed " +
                              (list.empty() ? "none" : list), key);
    }
  }
}

std::int64_t parse_integer(const std::string& name, const std::string& text, std::int64_t lo,
                           std::int64_t hi) {
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v < lo || v > hi) {
    throw ApiError(400, name + " = \"" + text + "\": allowed an integer from " +
                            std::to_string(lo) + " to " + std::to_string(hi), name);
  }
  return v;
}

Query::Query(const httplib::Request& req, std::initializer_list<const char*> allowed)
    : req_(req) {
  check_query(req, allowed);
}

Query::Query(const httplib::Request& req, const std::vector<std::string>& allowed) : req_(req) {
  check_query(req, allowed);
}

std::int64_t Query::integer(const char* name, std::int64_t fallback, std::int64_t lo,
                            std::int64_t hi) const {
  return has(name) ? parse_integer(name, req_.get_param_value(name), lo, hi) : fallback;
}

std::string Query::choice(const char* name, const std::string& fallback,
                          std::initializer_list<const char*> options) const {
  std::string v = text(name, fallback);
  std::string list;
  for (const char* o : options) {
    if (v == o) return v;
    list += (list.empty() ? "" : ", ") + std::string(o);
  }
  throw ApiError(400, std::string(name) + " = \"" + v + "\": allowed " + list, name);
}

double QueryParams::real(const std::string& name, double fallback,
                         const std::function<bool(double)>& ok, const std::string& allowed) const {
  return q_.real(name.c_str(), fallback, ok, allowed);
}

long long QueryParams::integer(const std::string& name, long long fallback, long long lo,
                               long long hi) const {
  return q_.integer(name.c_str(), fallback, lo, hi);
}

std::string QueryParams::choice(const std::string& name, const std::string& fallback,
                                const std::vector<std::string>& options) const {
  std::string v = q_.text(name.c_str(), fallback);
  std::string list;
  for (const std::string& o : options) {
    if (v == o) return v;
    list += (list.empty() ? "" : ", ") + o;
  }
  throw ApiError(400, name + " = \"" + v + "\": allowed " + list, name);
}

void QueryParams::refuse(const std::string& name, const std::string& message) const {
  throw ApiError(400, name + " = \"" + q_.text(name.c_str(), "") + "\": " + message, name);
}

}  // namespace gran
