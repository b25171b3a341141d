#include "server/http/access_policy.h"

#include <cctype>
#include <fstream>
#include <random>
#include <stdexcept>

#include "server/http/request_screen.h"

namespace gran {

namespace {

// Equal in time independent of where they differ.
bool same_secret(const std::string& a, const std::string& b) {
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
    diff |=
        static_cast<unsigned>(static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]));
  return diff == 0 && !a.empty();
}

// The value of cookie `name` in a Cookie header, or "".
std::string cookie_value(const std::string& header, const std::string& name) {
  std::size_t pos = 0;
  while (pos < header.size()) {
    std::size_t end = header.find(';', pos);
    if (end == std::string::npos) end = header.size();
    const std::string item = trim_blanks(header.substr(pos, end - pos));
    const std::size_t eq = item.find('=');
    if (eq != std::string::npos && item.substr(0, eq) == name) return item.substr(eq + 1);
    pos = end + 1;
  }
  return "";
}

// A host name that is the loopback: localhost, *.localhost, 127.0.0.0/8, ::1.
bool loopback_name(const std::string& h) {
  if (h == "localhost" || h == "::1" || h == "0:0:0:0:0:0:0:1") return true;
  if (h.size() > 10 && h.compare(h.size() - 10, 10, ".localhost") == 0) return true;
  if (h.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : h) {
    if (c == '.')
      ++dots;
    else if (!std::isdigit(static_cast<unsigned char>(c)))
      return false;
  }
  return dots == 3;
}

ApiError refused(int status, const std::string& message, const std::string& field) {
  return ApiError(status, message, field);
}

}  // namespace

std::string host_part(const std::string& authority) {
  std::string a = ascii_lower(trim_blanks(authority));
  if (!a.empty() && a.front() == '[') {
    const std::size_t close = a.find(']');
    return close == std::string::npos ? a : a.substr(1, close - 1);
  }
  const std::size_t colon = a.find(':');
  if (colon != std::string::npos && a.find(':', colon + 1) == std::string::npos) a.resize(colon);
  return a;
}

bool is_loopback_host(const std::string& host) {
  return loopback_name(host_part(host));
}

std::string make_token() {
  std::random_device rd;
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 4; ++i) {
    std::uint32_t w = rd();
    for (int k = 0; k < 8; ++k, w >>= 4) t += hex[w & 15u];
  }
  return t;
}

std::string read_token_file(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) {
    throw std::runtime_error("--token-file " + file + ": cannot read it");
  }
  line = trim_blanks(line);
  if (line.size() < 16) {
    throw std::runtime_error("--token-file " + file + ": the token (its first line) has " +
                             std::to_string(line.size()) + " characters; allowed at least 16");
  }
  for (char c : line) {
    if (static_cast<unsigned char>(c) <= 0x20 || c == ';' || c == ',' || c == '"' || c == '\\' ||
        static_cast<unsigned char>(c) >= 0x7f)
      throw std::runtime_error("--token-file " + file +
                               ": the token may hold printable ASCII other than space ; , \" \\");
  }
  return line;
}

std::optional<ApiError> check_access(const httplib::Request& req, const AccessPolicy& policy,
                                     bool& token_from_query) {
  token_from_query = false;
  const bool api = req.path == "/api" || req.path.rfind("/api/", 0) == 0;

  // 1. The token, off loopback (before anything else is said about the request).
  if (!policy.token.empty()) {
    bool ok = false;
    const std::string auth = req.get_header_value("Authorization");
    if (auth.size() > 7 && ascii_lower(auth.substr(0, 7)) == "bearer ")
      ok = same_secret(trim_blanks(auth.substr(7)), policy.token);
    if (!ok && req.has_param("token")) {
      ok = same_secret(req.get_param_value("token"), policy.token);
      token_from_query = ok;
    }
    if (!ok && req.has_header("Cookie"))
      ok = same_secret(cookie_value(req.get_header_value("Cookie"), kTokenCookie), policy.token);
    if (!ok) {
      return refused(
          401,
          "a token is required off loopback: open the URL granserve printed at its start "
          "(http://HOST:PORT/?token=...), or send \"Authorization: Bearer TOKEN\"",
          "token");
    }
  }

  // 2. The Host, on loopback: a page of another name resolving here (DNS
  // rebinding) names itself in Host.
  if (policy.token.empty() && req.has_header("Host")) {
    const std::string h = host_part(req.get_header_value("Host"));
    if (!loopback_name(h) && h != host_part(policy.host)) {
      return refused(403,
                     "Host \"" + req.get_header_value("Host").substr(0, 80) +
                         "\": this granserve listens on " + policy.host +
                         " and answers only to the loopback names (localhost, 127.0.0.1, [::1]); "
                         "to serve beyond it, start it with --host (a token is then required)",
                     "Host");
    }
  }

  // 3. Other origins: a browser names the page that sends a request.
  if (req.has_header("Origin")) {
    const std::string origin = ascii_lower(trim_blanks(req.get_header_value("Origin")));
    const std::string host = ascii_lower(trim_blanks(req.get_header_value("Host")));
    const bool same = origin == "http://" + host || origin == "https://" + host;
    if (!same) {
      return refused(403,
                     "Origin \"" + origin.substr(0, 80) +
                         "\": granserve answers only its own page (no cross-origin requests)",
                     "Origin");
    }
  }
  if (api && req.has_header("Sec-Fetch-Site")) {
    const std::string site = ascii_lower(req.get_header_value("Sec-Fetch-Site"));
    const bool navigation = ascii_lower(req.get_header_value("Sec-Fetch-Mode")) == "navigate" &&
                            (req.method == "GET" || req.method == "HEAD");
    if (site != "same-origin" && site != "none" && !navigation) {
      return refused(403,
                     "Sec-Fetch-Site \"" + site.substr(0, 40) +
                         "\": granserve answers only its own page (no cross-site requests)",
                     "Sec-Fetch-Site");
    }
  }

  // 4. Bodies are JSON. A form's types are refused even without a body: an
  // empty cross-site form POST (from a browser that names no origin) would
  // otherwise pause or reset a session.
  const std::string length = req.get_header_value("Content-Length");
  const bool has_body = !length.empty() && length != "0";
  std::string type = ascii_lower(req.get_header_value("Content-Type"));
  type = trim_blanks(type.substr(0, type.find(';')));
  const bool form = type == "application/x-www-form-urlencoded" || type == "multipart/form-data" ||
                    type == "text/plain";
  if (has_body || (api && form)) {
    if (type != "application/json") {
      return refused(415,
                     "Content-Type \"" + req.get_header_value("Content-Type").substr(0, 80) +
                         "\": a body must be JSON (Content-Type: application/json)",
                     "Content-Type");
    }
  }
  return std::nullopt;
}

}  // namespace gran
