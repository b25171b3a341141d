// The query string of a REST call, read from the request's URL only: the one
// reader of query parameters of every route.
//
// httplib merges the keys of a form-encoded body (what curl -d sends without a
// Content-Type) into Request::params, so a JSON body sent that way looked like
// an unknown query parameter. Every route checks its query here instead.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include <httplib.h>

#include "server/http/api_errors.h"
#include "server/io/analysis_table.h"

namespace gran {

/// ApiError 400 naming the first key of the URL's query outside `allowed`
/// and listing the allowed ones ("_", a cache-buster, is always allowed).
void check_query(const httplib::Request& req, std::initializer_list<const char*> allowed);
void check_query(const httplib::Request& req, const std::vector<std::string>& allowed);

/// `text` as an integer in [lo, hi], else ApiError 400 'name = "text":
/// allowed an integer from lo to hi' naming `name` (a parameter or header).
std::int64_t parse_integer(const std::string& name, const std::string& text, std::int64_t lo,
                           std::int64_t hi);

/// The query of one call: unknown keys and bad values are ApiError 400
/// naming the parameter, with what is allowed.
class Query {
 public:
  /// Checks the keys at once (check_query).
  Query(const httplib::Request& req, std::initializer_list<const char*> allowed);
  Query(const httplib::Request& req, const std::vector<std::string>& allowed);

  bool has(const char* name) const { return req_.has_param(name); }
  std::string text(const char* name, const std::string& fallback) const {
    return has(name) ? req_.get_param_value(name) : fallback;
  }
  /// A finite number satisfying `ok`, else 400 'name = "v": allowed <what>'.
  template <class Ok>
  double real(const char* name, double fallback, Ok ok, const std::string& what) const {
    if (!has(name)) return fallback;
    const std::string v = req_.get_param_value(name);
    double x = 0.0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x) || !ok(x)) {
      throw ApiError(400, std::string(name) + " = \"" + v + "\": allowed " + what, name);
    }
    return x;
  }
  /// An integer in [lo, hi] (parse_integer), or `fallback` when absent.
  std::int64_t integer(const char* name, std::int64_t fallback, std::int64_t lo,
                       std::int64_t hi) const;
  /// One of `options`, or `fallback` when absent.
  std::string choice(const char* name, const std::string& fallback,
                     std::initializer_list<const char*> options) const;

 private:
  const httplib::Request& req_;
};

/// An analysis' parameters from a query (server/io/analysis_table.h): bad
/// values are ApiError 400 naming the parameter.
class QueryParams : public ParamSource {
 public:
  explicit QueryParams(const Query& q) : q_(q) {}
  bool has(const std::string& name) const override { return q_.has(name.c_str()); }
  double real(const std::string& name, double fallback, const std::function<bool(double)>& ok,
              const std::string& allowed) const override;
  long long integer(const std::string& name, long long fallback, long long lo,
                    long long hi) const override;
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& options) const override;
  [[noreturn]] void refuse(const std::string& name, const std::string& message) const override;

 private:
  const Query& q_;
};

}  // namespace gran
