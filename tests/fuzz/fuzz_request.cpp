// libFuzzer target: a request's line and headers as granserve screens them
// (server/http/request_screen.h) and its URL query as the routes read it
// (server/http/http_query.h). The input is split into a target line and header
// lines; any input must end in an answer or an ApiError.
#include <cstdint>
#include <sstream>
#include <string>

#include <httplib.h>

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
  try {
    gran::check_query(req, {"since", "limit", "every"});
  } catch (const gran::ApiError&) {
  }
  return 0;
}
