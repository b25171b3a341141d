// /api/sessions and /api/sessions/{id}/...: create, list, describe, delete,
// config, run, pause, reset, occupation, stream, observables, snapshot.png,
// state (docs/api.md). The stream itself is HttpServer's (it holds the
// connection); the analyses are analysis_routes.cpp.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/util/format.h"
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/routes.h"
#include "server/io/errors.h"
#include "server/io/json_reader.h"
#include "server/render/render_worker.h"
#include "server/render/renderer.h"
#include "server/sessions/replay.h"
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

/// POST .../run's body: {"cycles": N or null, "wait": bool, "timeout": s}.
struct RunRequest {
  std::optional<double> cycles;  ///< none: until paused
  bool wait = false;             ///< answer when the run ends, not when it starts
  double timeout = 60.0;         ///< the longest wait (then 202 with the progress)
  bool pace_given = false;       ///< "pace" in the body: set it before the run
  std::optional<double> pace;    ///< null: as fast as possible
};

/// "pace": a number (simulated seconds per wall second) or null.
std::optional<double> read_pace(const json& v) {
  if (v.is_null()) return std::nullopt;
  if (!v.is_number()) {
    throw ApiError(400, "pace: expected a number of simulated seconds per wall second or null, got " +
                            show_json(v),
                   "pace");
  }
  return v.get<double>();
}

/// The longest a run may wait for its end before answering (seconds).
constexpr double kMaxRunWait = 3600.0;
/// Runs that may wait for their end at once (each holds an HTTP thread).
constexpr int kMaxWaitingRuns = 8;

/// "timeout": seconds in (0, kMaxRunWait], else 400 naming it.
double read_timeout(const json& t) {
  if (!t.is_number() || !(t.get<double>() > 0.0 && t.get<double>() <= kMaxRunWait)) {
    throw ApiError(400,
                   "timeout = " + show_json(t) + ": allowed a number of seconds in (0, " +
                       shortest(kMaxRunWait) + "]",
                   "timeout");
  }
  return t.get<double>();
}

RunRequest run_request(const json& body) {
  RunRequest r;
  ObjectReader in(body, "");
  if (const json* c = in.get("cycles"); c && !c->is_null()) {
    if (!c->is_number()) {
      throw ApiError(400, "cycles: expected a number or null, got " + show_json(*c), "cycles");
    }
    const double n = c->get<double>();
    if (!(n > 0.0 && n <= 1e9)) {
      throw ApiError(400, "cycles = " + show_json(*c) + ": allowed a number in (0, 1e9]", "cycles");
    }
    r.cycles = n;
  }
  if (const json* p = in.get("pace")) {
    r.pace_given = true;
    r.pace = read_pace(*p);
  }
  if (const json* w = in.get("wait")) {
    if (!w->is_boolean()) {
      throw ApiError(400, "wait: expected true or false, got " + show_json(*w), "wait");
    }
    r.wait = w->get<bool>();
  }
  if (const json* t = in.get("timeout")) {
    const double timeout = read_timeout(*t);
    if (!r.wait) {
      throw ApiError(400, "timeout: only with \"wait\": true", "timeout");
    }
    r.timeout = timeout;
  }
  in.finish();
  return r;
}

/// One of the kMaxWaitingRuns calls that may wait at once; ApiError 503
/// when all are taken.
class WaitSlot {
 public:
  explicit WaitSlot(std::atomic<int>& waiting) : waiting_(waiting) {
    if (waiting_.fetch_add(1) >= kMaxWaitingRuns) {
      waiting_.fetch_sub(1);
      throw ApiError(503, "more than " + std::to_string(kMaxWaitingRuns) +
                              " calls wait already (each holds a connection); run without "
                              "\"wait\" and poll GET /api/sessions/{id}, or retry",
                     "wait");
    }
  }
  ~WaitSlot() { waiting_.fetch_sub(1); }
  WaitSlot(const WaitSlot&) = delete;
  WaitSlot& operator=(const WaitSlot&) = delete;

 private:
  std::atomic<int>& waiting_;
};

/// Waits until `session` no longer runs, `timeout` passes, it is deleted or
/// the server stops; true when it stopped running.
bool wait_for_end(const Session& session, double timeout, const std::function<bool()>& stopping) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout));
  for (;;) {
    const SessionState state = session.state();
    if (state != SessionState::kRunning && state != SessionState::kBuilding) return true;
    if (session.closed() || (stopping && stopping())) return false;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
    session.wait_for_news(session.sample_count(), session.version(),
                          std::min(left + std::chrono::milliseconds(1), std::chrono::milliseconds(200)));
  }
}

/// One sample as an NDJSON line: the CSV's columns as keys ("seq", "t",
/// "cycle", .., "left_light", ..), integers where the CSV has them.
void append_sample_ndjson(std::string& out, const SeriesLayout& layout,
                          const std::vector<std::string>& keys, std::uint64_t seq,
                          const double* row) {
  // The CSV line, relabelled: one formatting of the numbers.
  std::string line;
  append_sample_csv(line, layout, seq, row);
  out += '{';
  std::size_t start = 0;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    std::size_t end = line.find_first_of(",\n", start);
    if (end == std::string::npos) end = line.size();
    if (k) out += ',';
    out += '"';
    out += keys[k];
    out += "\":";
    if (end == start) {
      out += "null";  // an empty CSV cell: not a number
    } else {
      out.append(line, start, end - start);
    }
    start = end + 1;
  }
  out += "}\n";
}

/// The keys of an NDJSON line: "seq" and the CSV's columns.
std::vector<std::string> ndjson_keys(const SeriesLayout& layout) {
  std::vector<std::string> keys{"seq"};
  for (const std::string& c : layout.columns()) keys.push_back(c);
  return keys;
}

/// Appends the samples of `rows` (the first is sample `first`) whose index
/// is a multiple of `every`, as CSV lines, or as NDJSON lines with `keys`.
void append_rows(std::string& out, const SeriesLayout& layout, bool csv,
                 const std::vector<std::string>& keys, std::uint64_t first,
                 const std::vector<double>& rows, std::uint64_t every) {
  const std::size_t width = static_cast<std::size_t>(layout.width());
  for (std::uint64_t i = 0; i < rows.size() / width; ++i) {
    if ((first + i) % every != 0) continue;
    csv ? append_sample_csv(out, layout, first + i, rows.data() + i * width)
        : append_sample_ndjson(out, layout, keys, first + i, rows.data() + i * width);
  }
}

/// Rows of a download read at a time: memory stays bounded (a few MB)
/// whatever the length, spilled blocks included.
constexpr std::uint64_t kDownloadBlockRows = 20000;

/// GET .../occupation?format=csv|ndjson without `limit`: every sample from
/// `since` up to the count at the request, streamed in blocks (chunked).
void stream_occupation(const std::shared_ptr<Session>& session, std::uint64_t since,
                       std::uint64_t every, bool csv, httplib::Response& res) {
  const std::uint64_t end = std::max(since, session->sample_count());
  res.set_header("X-Total-Samples", std::to_string(end));
  struct Cursor {
    std::uint64_t next = 0;
    bool header_sent = false;
    std::vector<std::string> keys;  // NDJSON's, from the first block's layout
  };
  auto cursor = std::make_shared<Cursor>();
  cursor->next = since;
  res.status = 200;
  res.set_chunked_content_provider(
      csv ? "text/csv" : "application/x-ndjson",
      [session, cursor, end, every, csv](std::size_t, httplib::DataSink& sink) {
        std::vector<double> rows;
        SeriesLayout layout;
        const std::uint64_t first = cursor->next;
        const std::uint64_t next =
            session->copy_rows(first, std::min(kDownloadBlockRows, end - first), rows, &layout);
        std::string out;
        if (!cursor->header_sent) {
          if (csv) {
            out += csv_header(layout);
          } else {
            cursor->keys = ndjson_keys(layout);
          }
          cursor->header_sent = true;
        }
        append_rows(out, layout, csv, cursor->keys, first, rows, every);
        if (!out.empty() && !sink.write(out.data(), out.size())) return false;  // client gone
        cursor->next = next;
        if (next >= end || next == first) sink.done();
        return true;
      });
}

/// GET .../occupation: the whole series as CSV or NDJSON (streamed), or a
/// page of it (JSON always; CSV and NDJSON with `limit`) that says so in
/// its body.
void send_occupation(const std::shared_ptr<Session>& session, const Query& q,
                     httplib::Response& res) {
  const std::uint64_t since = q.integer("since", 0, 0, kMaxIndex);
  const std::uint64_t limit = q.integer("limit", kMaxRowsPerResponse, 1, kMaxRowsPerResponse);
  const std::string format = q.choice("format", "json", {"json", "csv", "ndjson"});
  // Decimation: only the samples whose index is a multiple of `every` (the
  // `limit` samples from `since` are scanned; `next` is the first not scanned).
  const std::uint64_t every = q.integer("every", 1, 1, kMaxEvery);
  if (format != "json" && !q.has("limit")) {
    stream_occupation(session, since, every, format == "csv", res);
    return;
  }
  std::vector<double> rows;
  SeriesLayout layout;
  const std::uint64_t next = session->copy_rows(since, limit, rows, &layout);
  const std::size_t width = static_cast<std::size_t>(layout.width());
  const std::uint64_t n = rows.size() / width;
  const std::uint64_t total = session->sample_count();
  std::string out;
  out.reserve(n * (format == "json" ? 260 : 120) + 256);
  res.set_header("X-Next-Since", std::to_string(next));
  // What a page of CSV or NDJSON says about itself, as its last line.
  const std::string page = "{\"page\":{\"since\":" + std::to_string(since) +
                           ",\"next\":" + std::to_string(next) +
                           ",\"total\":" + std::to_string(total) + "}}";
  if (format == "csv") {
    out += csv_header(layout);
    append_rows(out, layout, true, {}, since, rows, every);
    out += "# page: samples " + std::to_string(since) + " to " + std::to_string(next) +
           " (exclusive) of " + std::to_string(total) + "; the next page is since=" +
           std::to_string(next) + "\n";
    res.status = 200;
    res.set_content(out, "text/csv");  // httplib 0.11 copies (no && overload)
    return;
  }
  if (format == "ndjson") {
    append_rows(out, layout, false, ndjson_keys(layout), since, rows, every);
    out += page + "\n";
    res.status = 200;
    res.set_content(out, "application/x-ndjson");
    return;
  }
  out += "{\"id\":" + json(session->id()).dump() + ",\"model\":\"" + to_string(layout.model) +
         "\",\"species\":" + json(layout.species).dump() + ",\"columns\":" +
         json(layout.columns()).dump() + ",\"samples\":[";
  bool first = true;
  for (std::uint64_t i = 0; i < n; ++i) {
    if ((since + i) % every != 0) continue;
    if (!first) out += ',';
    first = false;
    append_sample_json(out, layout, since + i, rows.data() + i * width);
  }
  json changes = json::array();
  for (const LiveChange& c : session->changes_since(since)) {
    if (c.seq > next) break;
    changes.push_back(live_change_json(c));
  }
  out += "],\"next\":" + std::to_string(next) + ",\"total\":" + std::to_string(total) +
         ",\"complete\":" + (next >= total ? "true" : "false") +
         ",\"changes\":" + changes.dump() + "}";
  res.status = 200;
  res.set_content(out, "application/json");
}

/// GET .../snapshot.png: the session's disks and barrier, rendered off-screen;
/// with ?cycle= the state at that cycle of the stored run, replayed on this
/// thread from the checkpoint before it (the scrubber's picture; at most a
/// checkpoint's interval of replay, about a second of the worker's running).
void send_snapshot(Session& session, const Query& q, RenderWorker& renderer,
                   const std::function<bool()>& stopping, httplib::Response& res) {
  const int width = static_cast<int>(q.integer("width", 800, 1, kMaxRenderSize));
  const bool captioned = q.choice("caption", "0", {"0", "1"}) == "1";
  int height = static_cast<int>(
      q.integer("height", 600, captioned ? kMinCaptionedHeight : 1, kMaxRenderSize));
  const bool bed = q.choice("crop", "box", {"box", "bed"}) == "bed";
  Snapshot snap;
  if (q.has("cycle")) {
    const double cycle = q.real(
        "cycle", 0.0, [](double x) { return x >= 0.0; }, "a cycle >= 0");
    RunRecord record = session.run_record();
    try {
      check_replay_range(record, cycle, cycle);
    } catch (const DomainError& e) {  // it names from: here the parameter is cycle
      const std::string what = e.what();
      throw DomainError(e.kind(), "cycle" + what.substr(what.find(" = ")), "cycle");
    }
    Replay replay(std::move(record), [&] { return stopping() || session.closed(); });
    snap = replay.at(cycle);
  } else {
    snap = session.snapshot();
  }
  std::string caption = captioned ? snapshot_caption(snap, session.preset()) : "";
  const double view_top = bed ? bed_top(snap) : 0.0;
  if (bed && !q.has("height")) {
    // Cropped without a height: as high as the bed's view needs at this width.
    height = fitted_height(snap, width, view_top);
    if (captioned) height = std::max(kMinCaptionedHeight, height + caption_band_height(height));
    height = std::min(height, kMaxRenderSize);
  }
  res.set_header("X-Snapshot-Cycle", shortest(snap.cycle));
  auto png = renderer.submit(std::move(snap), width, height, std::move(caption), view_top);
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
  // Each waiting run holds an HTTP thread: at most kMaxWaitingRuns at once.
  const auto waiting = std::make_shared<std::atomic<int>>(0);
  route("POST", sid + "/run", [ctx, waiting](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    const RunRequest run = run_request(parse_json_object(req.body));
    std::optional<WaitSlot> slot;
    if (run.wait) slot.emplace(*waiting);  // before the run: a 503 starts nothing
    if (run.pace_given) session->set_pace(run.pace);
    session->run(run.cycles);
    // With "wait": the answer comes when the run ends (200), or with the
    // progress so far when the timeout runs out first (202: still running).
    const bool ended = !run.wait || wait_for_end(*session, run.timeout, ctx->stopping);
    send_json(res, ended ? 200 : 202, session->status());
  });

  // POST .../wait {"timeout": s}: answers when the session no longer runs.
  route("POST", sid + "/wait", [ctx, waiting](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    double timeout = RunRequest{}.timeout;
    {
      const json body = parse_json_object(req.body);
      ObjectReader in(body, "");
      if (const json* t = in.get("timeout")) timeout = read_timeout(*t);
      in.finish();
    }
    const WaitSlot slot(*waiting);
    const bool ended = wait_for_end(*session, timeout, ctx->stopping);
    send_json(res, ended ? 200 : 202, session->status());
  });

  // POST .../pace {"pace": x | null}: the watch mode, live (Session::set_pace).
  route("POST", sid + "/pace", [ctx](const httplib::Request& req, httplib::Response& res) {
    auto session = ctx->sessions.get(req.matches[1]);
    check_query(req, {});
    const json body = parse_json_object(req.body);
    ObjectReader in(body, "");
    const json* p = in.get("pace");
    if (!p) throw ApiError(400, "pace: missing (a number, or null for as fast as possible)", "pace");
    const std::optional<double> pace = read_pace(*p);
    in.finish();
    session->set_pace(pace);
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
    send_occupation(ctx->sessions.get(req.matches[1]), q, res);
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

  route("GET", sid + "/snapshot.png", [ctx](const httplib::Request& req, httplib::Response& res) {
    const Query q(req, {"width", "height", "caption", "crop", "cycle"});
    send_snapshot(*ctx->sessions.get(req.matches[1]), q, ctx->renderer, ctx->stopping, res);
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
