// The route table of granserve (docs/api.md): HttpServer owns it, and each
// resource's file adds its routes through an AddRoute. A handler throws what
// goes wrong; the table turns it into the JSON error body (api_errors.h).
//   http_server.cpp      the table, the listener, the static files, the SSE stream
//   meta_routes.cpp      /api/health, /api/openapi.json, /api/presets
//   session_routes.cpp   /api/sessions and /api/sessions/{id}/...
//   analysis_routes.cpp  /api/sessions/{id}/analysis/..., /api/analyses
//   movie_routes.cpp     /api/sessions/{id}/movie, .../trajectory
//   frame_routes.cpp     /api/sessions/{id}/frames
//   phase_routes.cpp     /api/phase-diagrams
//   sweep_routes.cpp     /api/sweeps
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

namespace gran {

class AnalysisTasks;
class SessionManager;
class PhaseJobs;
class SweepJobs;
class PresetStore;
class RenderWorker;
class Session;

using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;
/// Adds one route (method, regex pattern, handler) to the server's table.
using AddRoute =
    std::function<void(const std::string& method, const std::string& pattern, Handler)>;

/// Sets the status and `body` as application/json (invalid UTF-8 quoted from
/// a request is replaced, never thrown on).
void send_json(httplib::Response& res, int status, const nlohmann::json& body);

/// GET /api/health, /api/openapi.json, /api/presets, /api/presets/{name}.
/// `problems` lists what keeps the server from working fully (a data dir
/// that takes no writes): GET /api/health says "degraded" with them.
void install_meta_routes(const AddRoute& route, const PresetStore& presets,
                         const std::function<std::vector<std::string>()>& problems);

/// What the session routes use; all must outlive the routes.
struct SessionRoutes {
  SessionManager& sessions;
  RenderWorker& renderer;
  /// Serves GET .../stream from sample `from` on, the samples whose index
  /// is a multiple of `every` (HttpServer holds the connection and bounds
  /// the open streams).
  std::function<void(const std::shared_ptr<Session>&, std::uint64_t from, std::uint64_t every,
                     httplib::Response&)>
      stream;
  /// True once the server stops: a run that waits answers at once.
  std::function<bool()> stopping;
};
void install_session_routes(const AddRoute& route, SessionRoutes context);

/// The analyses of a session. Each handler copies the session's samples
/// (under the session's lock) or its observables (one copy made by the worker
/// between chunks) and computes on the HTTP thread: an analysis never runs
/// on, nor holds up, the simulation's worker thread; `tasks` bounds each in
/// time, cancels them when granserve stops and lists them (GET
/// /api/analyses). `sessions` and `tasks` must outlive the routes.
void install_analysis_routes(const AddRoute& route, SessionManager& sessions,
                             AnalysisTasks& tasks);

/// What the frame stream uses (frame_routes.cpp); `sessions` must outlive
/// the routes.
struct FrameRoutes {
  SessionManager* sessions = nullptr;
  /// True once the server stops: the streams end.
  std::function<bool()> stopping;
  /// Takes one of the server's open streams for this connection (false when
  /// all are taken) and calls `on_gone` if its client hangs up;
  /// close_stream() gives it back.
  std::function<bool(std::function<void()> on_gone)> open_stream;
  std::function<void()> close_stream;
};
/// GET /api/sessions/{id}/frames: the session's pictures as MJPEG, live or
/// replayed from a cycle.
void install_frame_routes(const AddRoute& route, FrameRoutes context);

/// What the movie route uses; `sessions` must outlive the routes.
struct MovieRoutes {
  SessionManager* sessions = nullptr;
  /// A movie is listed there with its progress, and cancelled when its
  /// client hangs up.
  AnalysisTasks* tasks = nullptr;
  /// True once the server stops: a movie in progress is abandoned (503).
  std::function<bool()> stopping;
};
/// GET /api/sessions/{id}/movie: one movie at a time per server, made on a
/// thread of its own (movie_routes.cpp).
void install_movie_routes(const AddRoute& route, MovieRoutes context);

/// POST/GET /api/phase-diagrams and GET/DELETE /api/phase-diagrams/{id};
/// `jobs` must outlive the routes.
void install_phase_routes(const AddRoute& route, PhaseJobs& jobs);

/// POST/GET /api/sweeps and GET/DELETE /api/sweeps/{id} (GET with
/// ?format=csv); `jobs` must outlive the routes.
void install_sweep_routes(const AddRoute& route, SweepJobs& jobs);

}  // namespace gran
