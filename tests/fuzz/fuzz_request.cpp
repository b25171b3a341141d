// libFuzzer target: a request's line and headers as granserve screens them
// (server/http/request_screen.h) and checks who sends them (access_policy.h:
// Host, Origin, Sec-Fetch-Site, Content-Type, the token in a header, the
// query or a cookie), and its URL query as the routes read it
// (server/http/http_query.h). The input is split into a target line and header
// lines; any input must end in an answer or an ApiError.
#include <cstdint>
#include <sstream>
#include <string>

#include <httplib.h>

#include "server/http/access_policy.h"
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/request_screen.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  httplib::Request req;
  std::string line;
  std::getline(in, req.method, ' ');
  std::getline(in, req.target);
  req.path = req.target.substr(0, req.target.find('?'));
  if (req.target.find('?') != std::string::npos) {
    httplib::detail::parse_query_text(req.target.substr(req.target.find('?') + 1), req.params);
  }
  while (std::getline(in, line)) {
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    req.headers.emplace(line.substr(0, colon), line.substr(colon + 1));
  }
  (void)gran::screen_request(req, {});
  bool from_query = false;
  (void)gran::check_access(req, {"127.0.0.1", 8080, ""}, from_query);
  (void)gran::check_access(req, {"0.0.0.0", 8080, "0123456789abcdef0123456789abcdef"}, from_query);
  (void)gran::host_part(req.get_header_value("Host"));
  try {
    gran::check_query(req, {"since", "limit", "every"});
  } catch (const gran::ApiError&) {
  }
  return 0;
}
