// /api/sessions and /api/sessions/{id}/...: create, list, describe, delete,
// config, run, pause, reset, occupation, stream, observables, snapshot.png,
// state (docs/api.md). The stream itself is HttpServer's (it holds the
// connection); the analyses are analysis_routes.cpp.
#include <cstdint>
#include <future>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/routes.h"
#include "server/io/json_reader.h"
#include "server/render/render_worker.h"
#include "server/render/renderer.h"
#include "server/sessions/sample_series.h"
#include "server/sessions/session.h"
#include "server/sessions/session_manager.h"

namespace gran {

namespace {

using nlohmann::json;

constexpr std::int64_t kMaxRowsPerResponse = 100000;
/// The largest sample index a query may name (since, Last-Event-ID).
constexpr std::int64_t kMaxIndex = INT64_MAX;
constexpr auto kRenderTimeout = std::chrono::seconds(30);
/// The largest decimation of a series or stream (?every=).
constexpr std::int64_t kMaxEvery = 1000000;

/// A body that must be empty or an empty JSON object.
void expect_empty_body(const httplib::Request& req) {
  const json body = parse_json_object(req.body);
  if (!body.empty()) {
    throw ApiError(400, "unknown key \"" + body.begin().key() + "\": this call takes no body",
                   body.begin().key());
  }
}

/// POST .../run's body: {"cycles": N or null}; none means "until paused".
std::optional<double> run_cycles(const json& body) {
  std::optional<double> cycles;
  ObjectReader in(body, "");
  if (const json* c = in.get("cycles"); c && !c->is_null()) {
    if (!c->is_number()) {
      throw ApiError(400, "cycles: expected a number or null, got " + show_json(*c), "cycles");
    }
    const double n = c->get<double>();
    if (!(n > 0.0 && n <= 1e9)) {
      throw ApiError(400, "cycles = " + show_json(*c) + ": allowed a number in (0, 1e9]", "cycles");
    }
    cycles = n;
  }
  in.finish();
  return cycles;
}

/// GET .../occupation: a page of the series as JSON or CSV.
void send_occupation(Session& session, const Query& q, httplib::Response& res) {
  const std::uint64_t since = q.integer("since", 0, 0, kMaxIndex);
  const std::uint64_t limit = q.integer("limit", kMaxRowsPerResponse, 1, kMaxRowsPerResponse);
  const std::string format = q.choice("format", "json", {"json", "csv"});
  // Decimation: only the samples whose index is a multiple of `every` (the
  // `limit` samples from `since` are scanned; `next` is the first not scanned).
  const std::uint64_t every = q.integer("every", 1, 1, kMaxEvery);
  std::vector<double> rows;
  SeriesLayout layout;
  const std::uint64_t next = session.copy_rows(since, limit, rows, &layout);
  const std::size_t width = static_cast<std::size_t>(layout.width());
  const std::uint64_t n = rows.size() / width;
  std::string out;
  out.reserve(n * (format == "csv" ? 120 : 260) + 256);
  res.set_header("X-Next-Since", std::to_string(next));
  if (format == "csv") {
    out += csv_header(layout);
    for (std::uint64_t i = 0; i < n; ++i) {
      if ((since + i) % every != 0) continue;
      append_sample_csv(out, layout, since + i, rows.data() + i * width);
    }
    res.status = 200;
    res.set_content(out, "text/csv");  // httplib 0.11 copies (no && overload)
    return;
  }
  out += "{\"id\":" + json(session.id()).dump() + ",\"model\":\"" + to_string(layout.model) +
         "\",\"species\":" + json(layout.species).dump() + ",\"samples\":[";
  bool first = true;
  for (std::uint64_t i = 0; i < n; ++i) {
    if ((since + i) % every != 0) continue;
    if (!first) out += ',';
    first = false;
    append_sample_json(out, layout, since + i, rows.data() + i * width);
  }
  json changes = json::array();
  for (const LiveChange& c : session.changes_since(since)) {
    if (c.seq > next) break;
    changes.push_back(live_change_json(c));
  }
  out += "],\"next\":" + std::to_string(next) +
         ",\"total\":" + std::to_string(session.sample_count()) + ",\"changes\":" + changes.dump() +
         "}";
  res.status = 200;
  res.set_content(out, "application/json");
}

/// GET .../snapshot.png: the session's disks and barrier, rendered off-screen.
void send_snapshot(Session& session, const Query& q, RenderWorker& renderer,
                   httplib::Response& res) {
  const int width = static_cast<int>(q.integer("width", 800, 1, kMaxRenderSize));
  const bool captioned = q.choice("caption", "0", {"0", "1"}) == "1";
  const int height = static_cast<int>(
      q.integer("height", 600, captioned ? kMinCaptionedHeight : 1, kMaxRenderSize));
  Snapshot snap = session.snapshot();
  std::string caption = captioned ? snapshot_caption(snap, session.preset()) : "";
  auto png = renderer.submit(std::move(snap), width, height, std::move(caption));
  if (!png) throw ApiError(503, "the renderer is busy; retry shortly");
  if (png->wait_for(kRenderTimeout) != std::future_status::ready) {
    throw ApiError(503, "rendering took longer than 30 s");
  }
  std::string bytes;
  try {
    bytes = png->get();
  } catch (const CaptionUnavailable& e) {
    throw ApiError(501, e.what());
  }
  res.set_header("Cache-Control", "no-store");
  res.status = 200;
  res.set_content(bytes, "image/png");  // httplib 0.11 copies
}

using Context = std::shared_ptr<const SessionRoutes>;
/// The pattern of /api/sessions/{id}.
constexpr const char* kSessionPath = "/api/sessions/([^/]+)";

/// List, create, describe, delete; the config and its live changes.
void install_lifecycle_routes(const AddRoute& route, const Context& ctx) {
  const std::string sid = kSessionPath;
  route("GET", "/api/sessions", [ctx](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    json list = json::array();
    for (const auto& s : ctx->sessions.list()) list.push_back(s->status());
    send_json(res, 200, {{"sessions", list}, {"max_sessions", ctx->sessions.max_sessions()}});
  });

  route("POST", "/api/sessions", [ctx](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    const json body = parse_json_object(req.body);
    auto session = ctx->sessions.create(body);
    res.set_header("Location", "/api/sessions/" + session->id());
    // 202: accepted, the engine still being built on the session's worker.
    const json d = session->describe();
    send_json(res, d["state"] == "building" ? 202 : 201, d);
  });

  route("GET", sid, [ctx](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    send_json(res, 200, ctx->sessions.get(req.matches[1])->describe());
  });

  route("DELETE", sid, [ctx](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    ctx->sessions.remove(req.matches[1]);
    res.status = 204;
  });

  route("GET", sid + "/config", [ctx](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    const json d = ctx->sessions.get(req.matches[1])->describe();
    send_json(res, 200,
              {{"config", d["config"]}, {"derived", d["derived"]}, {"live_keys", d["live_keys"]}});
  });

  route("PATCH", sid + "/config", [ctx](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    const json patch = parse_json_object(req.body);
    send_json(res, 200, session->patch_config(patch));
  });
}

/// Run, pause, reset.
void install_control_routes(const AddRoute& route, const Context& ctx) {
  const std::string sid = kSessionPath;
  route("POST", sid + "/run", [ctx](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    const std::optional<double> cycles = run_cycles(parse_json_object(req.body));
    session->run(cycles);
    send_json(res, 200, session->status());
  });

  route("POST", sid + "/pause", [ctx](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    expect_empty_body(req);
    session->pause();
    ctx->sessions.save(session, std::cerr);  // with --data-dir: a pause is a save point
    send_json(res, 200, session->status());
  });

  route("POST", sid + "/reset", [ctx](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    expect_empty_body(req);
    session->reset();
    send_json(res, 200, session->status());
  });
}

/// What a session holds: its series (a page, a stream), observables, a
/// picture, its whole state.
void install_data_routes(const AddRoute& route, const Context& ctx) {
  const std::string sid = kSessionPath;
  route("GET", sid + "/occupation", [ctx](const httplib::Request& req, httplib::Response& res) {
    const Query q(req, {"since", "limit", "format", "every"});  // its 400s before a 404
    send_occupation(*ctx->sessions.get(req.matches[1]), q, res);
  });

  route("GET", sid + "/stream", [ctx](const httplib::Request& req, httplib::Response& res) {
    const Query q(req, {"since", "every"});
    auto session = ctx->sessions.get(req.matches[1]);
    std::uint64_t from = q.integer("since", 0, 0, kMaxIndex);
    const std::uint64_t every = q.integer("every", 1, 1, kMaxEvery);
    if (req.has_header("Last-Event-ID")) {
      const std::string last = req.get_header_value("Last-Event-ID");
      if (!last.empty()) from = parse_integer("Last-Event-ID", last, 0, kMaxIndex) + 1;
    }
    ctx->stream(session, from, every, res);
  });

  route("GET", sid + "/observables", [ctx](const httplib::Request& req,
                                            httplib::Response& res) {
    check_query(req, {});
    auto session = ctx->sessions.get(req.matches[1]);
    json body = session->observables();
    const json status = session->status();
    body["id"] = session->id();
    body["t"] = status["t"];
    body["cycle"] = status["cycle"];
    send_json(res, 200, body);
  });

  route("GET", sid + "/snapshot.png", [ctx](const httplib::Request& req,
                                             httplib::Response& res) {
    const Query q(req, {"width", "height", "caption"});
    send_snapshot(*ctx->sessions.get(req.matches[1]), q, ctx->renderer, res);
  });

  route("GET", sid + "/state", [ctx](const httplib::Request& req, httplib::Response& res) {
    const Query q(req, {"samples"});
    auto session = ctx->sessions.get(req.matches[1]);
    const bool with_samples = q.choice("samples", "true", {"true", "false"}) == "true";
    send_json(res, 200, session->state_document(with_samples));
  });
}

}  // namespace

void install_session_routes(const AddRoute& route, SessionRoutes context) {
  // Shared by the handlers, which outlive this call.
  const auto ctx = std::make_shared<const SessionRoutes>(std::move(context));
  install_lifecycle_routes(route, ctx);
  install_control_routes(route, ctx);
  install_data_routes(route, ctx);
}

}  // namespace gran
