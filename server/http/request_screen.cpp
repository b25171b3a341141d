#include "server/http/request_screen.h"

#include <algorithm>
#include <cctype>
#include <regex>
#include <string>

namespace gran {

namespace {

bool has_control(const std::string& s) {
  return std::any_of(s.begin(), s.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return (u < 0x20 && u != '\t') || u == 0x7f;
  });
}

bool plain_decimal(const std::string& s) {
  return !s.empty() && s.size() <= 18 &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

std::string ascii_lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim_blanks(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r\n");
  return a == std::string::npos ? std::string()
                                : s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

bool is_page_file(const std::string& path) {
  static const std::regex js("/js/[a-z0-9_-]+\\.js");
  return path == "/" || path == "/index.html" || path == "/docs.html" || path == "/style.css" ||
         path == "/node_modules/uplot/dist/uPlot.esm.js" ||
         path == "/node_modules/uplot/dist/uPlot.min.css" ||
         path == "/node_modules/marked/lib/marked.esm.js" || std::regex_match(path, js);
}

bool is_docs_file(const std::string& path) {
  static const std::regex doc(
      "/docs/([a-z0-9_-]+\\.md|figures/[A-Za-z0-9_.-]+\\.(png|svg)|examples/[a-z0-9_-]+\\.ipynb)");
  return std::regex_match(path, doc);
}

std::optional<ApiError> screen_request(const httplib::Request& req,
                                       const std::filesystem::path& web_root) {
  for (const auto& [name, value] : req.headers) {
    if (has_control(name) || has_control(value)) {
      return ApiError(400, "header " + (has_control(name) ? std::string("name") : name) +
                               ": a control character (NUL, CR, LF, ...) is not allowed",
                      "header");
    }
  }
  const std::size_t lengths = req.get_header_value_count("Content-Length");
  if (lengths > 0) {
    const std::string first = req.get_header_value("Content-Length", 0);
    for (std::size_t k = 0; k < lengths; ++k) {
      const std::string v = req.get_header_value("Content-Length", k);
      if (!plain_decimal(v)) {
        return ApiError(400, "Content-Length = \"" + v.substr(0, 40) +
                                 "\": allowed a decimal number of bytes",
                        "Content-Length");
      }
      if (v != first) {
        return ApiError(400, "Content-Length given twice with different values (" + first +
                                 ", " + v + ")",
                        "Content-Length");
      }
    }
  }
  if (req.has_header("Transfer-Encoding")) {
    if (lengths > 0) {
      return ApiError(400, "Content-Length together with Transfer-Encoding (RFC 9112 6.3)",
                      "Transfer-Encoding");
    }
    return ApiError(411, "Transfer-Encoding \"" + req.get_header_value("Transfer-Encoding").substr(0, 40) +
                             "\": send the body with a Content-Length instead (every body must "
                             "say its length, so that --max-body-mib holds)",
                    "Transfer-Encoding");
  }
  const std::string raw = req.target.substr(0, req.target.find('?'));
  const std::string lraw = ascii_lower(raw);
  for (const char* bad : {"%2f", "%5c", "%00"}) {
    if (lraw.find(bad) != std::string::npos) {
      return ApiError(400, "path " + raw.substr(0, 80) +
                               ": an encoded '/', '\\' or NUL is not allowed in a path",
                      "path");
    }
  }
  const bool api = req.path == "/api" || req.path.rfind("/api/", 0) == 0;
  if (!api && (req.method == "GET" || req.method == "HEAD") && !is_docs_file(req.path)) {
    if (!is_page_file(req.path)) {
      return ApiError(404, "no file " + req.path.substr(0, 80) + " (granserve serves the page's "
                                                                 "own files, /docs/ and /api/ only)",
                      "path");
    }
    if (!web_root.empty() && req.path != "/") {
      // No symbolic link on the way: the file's canonical path is its path.
      std::error_code ec;
      const std::filesystem::path file = web_root / req.path.substr(1);
      const std::filesystem::path real = std::filesystem::canonical(file, ec);
      if (ec || real != file.lexically_normal()) {
        return ApiError(404, "no file " + req.path.substr(0, 80), "path");
      }
    }
  }
  return std::nullopt;
}

}  // namespace gran
