// The checks every request passes before httplib reads its body
// (granserve's pre-routing handler). httplib 0.11 accepts framings RFC 9112
// requires a server to refuse, reads chunked bodies past the payload limit,
// decodes %2F before routing, and serves whatever lies under the web root;
// each is refused here as a class:
//   - a header name or value holding a control character (NUL, CR, LF, ...);
//   - Content-Length that is not a plain decimal number, or given twice with
//     different values, or together with Transfer-Encoding (400);
//   - any Transfer-Encoding (411 Length Required: a body must say its length,
//     so that --max-body-mib holds for every body);
//   - a path with an encoded '/', '\' or NUL (%2F, %5C, %00): routes match
//     the raw path's segments;
//   - a GET or HEAD outside /api/ that is not one of the page's own files
//     (index.html, style.css, js/*.js, uPlot's two files), or that reaches
//     them through a symbolic link (404).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <httplib.h>

#include "server/http/api_errors.h"

namespace gran {

/// nullopt when the request may go on; else the error to answer with (the
/// connection is then closed).
std::optional<ApiError> screen_request(const httplib::Request& req,
                                       const std::filesystem::path& web_root_canonical);

/// `s` in lower case, ASCII only (header values, tokens, paths).
std::string ascii_lower(std::string s);
/// `s` without the blanks (space, tab, CR, LF) at its ends.
std::string trim_blanks(const std::string& s);

/// Whether `path` (a request path, already decoded) names one of the page's
/// own files.
bool is_page_file(const std::string& path);
/// Whether `path` is a document served under /docs/: a top-level .md of
/// docs/, a figure (docs/figures/*.png|svg) or a notebook of docs/examples.
bool is_docs_file(const std::string& path);

}  // namespace gran
