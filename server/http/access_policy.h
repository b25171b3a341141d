// Who may drive granserve (docs/api.md, "Security"), checked on every request
// after screen_request and before any route:
//   - a body is JSON: a request with a non-empty body whose Content-Type is
//     not application/json is 415 (a cross-site form or text/plain POST is a
//     "simple" request no browser asks permission for), and so is a form's type
//     on /api/ even without a body;
//   - no web page of another origin drives the server: an Origin header that
//     is not this server's own, or Sec-Fetch-Site cross-site / same-site on a
//     request to /api/ other than a navigation, is 403;
//   - on loopback, the Host header names the loopback (localhost, 127.x.x.x,
//     [::1]) or the --host given: a foreign name (DNS rebinding) is 403;
//   - off loopback a token is required on every request (401 without it):
//     "Authorization: Bearer T", "?token=T" (the URL granserve prints) or the
//     cookie the first such visit sets (HttpOnly, SameSite=Strict).
#pragma once

#include <optional>
#include <string>

#include <httplib.h>

#include "server/http/api_errors.h"

namespace gran {

struct AccessPolicy {
  std::string host;   ///< --host as given
  int port = 0;       ///< the bound port
  std::string token;  ///< empty: none required (loopback without --token-file)
};

/// Whether `host` (an address or name, as --host takes it) is a loopback one.
bool is_loopback_host(const std::string& host);

/// A fresh token: 32 hex digits from std::random_device.
std::string make_token();

/// The token in --token-file's FILE (its first line, at least 16
/// characters); throws std::runtime_error naming the file otherwise.
std::string read_token_file(const std::string& file);

/// The cookie that carries the token (granserve_token).
inline constexpr const char* kTokenCookie = "granserve_token";

/// nullopt when `req` may go on; else the refusal. Sets `token_from_query`
/// when the request carried a valid ?token= (the caller removes the
/// parameter and sets the cookie on the answer).
std::optional<ApiError> check_access(const httplib::Request& req, const AccessPolicy& policy,
                                     bool& token_from_query);

/// The host part of a Host header or an Origin's authority ("[::1]:8080" ->
/// "::1", "Localhost:80" -> "localhost").
std::string host_part(const std::string& authority);

}  // namespace gran
