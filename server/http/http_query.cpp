#include "server/http/http_query.h"

#include <string>
#include <vector>

#include <httplib.h>

#include "server/io/api_errors.h"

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
  for (const std::string& key : url_query_keys(req)) {
    if (key == "_") continue;
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw ApiError(400, "unknown query parameter \"" + key + "\": allowed " +
                              (list.empty() ? "none" : list), key);
    }
  }
}

}  // namespace gran
