// The analyses of a session over REST: GET /api/sessions/{id}/analysis/
// residence | spectrum | regime | velocity | profiles | energy (docs/api.md).
// Each handler copies the session's samples (under the session's lock) or its
// observables (one copy made by the worker between chunks) and then computes
// on the HTTP thread: an analysis never runs on, nor holds up, the
// simulation's worker thread.
#pragma once

#include <functional>
#include <string>

#include <httplib.h>

namespace gran {

class SessionManager;

using AnalysisHandler = std::function<void(const httplib::Request&, httplib::Response&)>;
/// Adds one route (method, regex pattern, handler) to the server's table.
using AddRoute =
    std::function<void(const std::string& method, const std::string& pattern, AnalysisHandler)>;

/// Registers the analysis routes with `route`; `sessions` must outlive them.
void install_analysis_routes(const AddRoute& route, SessionManager& sessions);

}  // namespace gran
