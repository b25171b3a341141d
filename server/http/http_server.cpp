#include "server/http/http_server.h"

#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/http/access_policy.h"
#include "server/http/api_errors.h"
#include "server/http/connection_guard.h"
#include "server/http/http_query.h"
#include "server/http/request_screen.h"
#include "server/http/routes.h"
#include "server/io/data_dir_lock.h"
#include "server/io/presets.h"
#include "server/render/render_worker.h"
#include "server/sessions/analysis_tasks.h"
#include "server/sessions/phase_jobs.h"
#include "server/sessions/sample_series.h"
#include "server/sessions/session.h"
#include "server/sessions/session_manager.h"
#include "server/sessions/sweep_jobs.h"

#ifndef GRAN_VERSION
#define GRAN_VERSION "0.0.0"
#endif

namespace gran {

void send_json(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  // replace: an error message may quote invalid UTF-8 from a request.
  res.set_content(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                  "application/json");
}

namespace {

/// GET /docs/NAME: a file of the docs dir (is_docs_file said which), as
/// UTF-8 text for Markdown and notebooks, PNG or SVG for figures; 404 when
/// missing or reached through a symbolic link.
void serve_doc(const std::filesystem::path& dir, const std::string& path,
               httplib::Response& res) {
  std::error_code ec;
  const std::filesystem::path file = dir / path.substr(std::string("/docs/").size());
  const std::filesystem::path real = std::filesystem::canonical(file, ec);
  const std::filesystem::path root = std::filesystem::canonical(dir, ec);
  if (ec || real != std::filesystem::absolute(file).lexically_normal() ||
      real.string().rfind(root.string() + "/", 0) != 0) {
    send_json(res, 404, error_body(404, "no document " + path.substr(0, 80), "path"));
    return;
  }
  std::ifstream in(real, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const std::string ext = real.extension().string();
  const char* type = ext == ".png"   ? "image/png"
                     : ext == ".svg" ? "image/svg+xml"
                     : ext == ".ipynb" ? "application/x-ipynb+json"
                                       : "text/plain; charset=utf-8";  // Markdown, shown as text
  res.set_header("Cache-Control", "no-cache");
  res.status = 200;
  res.set_content(text.str(), type);
}
/// Pending connections the kernel queues before accept (was httplib's 5).
constexpr int kListenBacklog = 1024;
}  // namespace

namespace {

using nlohmann::json;

constexpr std::uint64_t kRowsPerStreamWrite = 512;
constexpr auto kStreamPoll = std::chrono::milliseconds(250);
constexpr auto kStreamKeepalive = std::chrono::seconds(15);

void send_error(httplib::Response& res) {
  const auto [status, body] = current_exception_to_error();
  send_json(res, status, body);
  // A 503 is a "not now": busy, out of budget, a data dir that takes no writes.
  if (status == 503) res.set_header("Retry-After", "2");
}

// SSE framing of one sample: "id: SEQ\ndata: JSON\n\n".
void append_sse_sample(std::string& out, const SeriesLayout& layout, std::uint64_t seq,
                       const double* row) {
  out += "id: ";
  out += std::to_string(seq);
  out += "\ndata: ";
  append_sample_json(out, layout, seq, row);
  out += "\n\n";
}

}  // namespace

const char* granserve_version() { return GRAN_VERSION; }

struct HttpServer::Impl {
  ServerOptions options;
  // First in, last out: the data dir stays locked until every member that
  // saves into it is gone.
  std::unique_ptr<DataDirLock> data_lock;
  AccessPolicy access;
  std::unique_ptr<PresetStore> presets;
  std::unique_ptr<SessionManager> sessions;
  std::unique_ptr<PhaseJobs> phases;
  std::unique_ptr<SweepJobs> sweeps;
  std::unique_ptr<RenderWorker> renderer;
  std::unique_ptr<AnalysisTasks> analyses;
  httplib::Server http;
  int port = -1;
  std::atomic<int> streams{0};
  std::filesystem::path web_root_canonical;
  int listen_socket = -1;
  std::unique_ptr<ConnectionGuard> guard;
  std::filesystem::path docs_dir;  ///< served under /docs/
  std::atomic<bool> stopping{false};

  // Routes: pattern -> method -> handler; methods not listed answer 405.
  std::vector<std::pair<std::string, std::map<std::string, Handler>>> routes;
  // The same, compiled, with 405s filled in: for requests httplib would
  // refuse before routing (a POST without Content-Length, as `curl -X POST`
  // sends it).
  std::vector<std::pair<std::regex, std::map<std::string, Handler>>> dispatch_table;

  void route(const std::string& method, const std::string& pattern, Handler handler);
  void install_routes();
  void register_routes();
  /// Runs the route's handler for `req`; false when no route matches.
  bool dispatch(const httplib::Request& req, httplib::Response& res) const;
  int max_streams() const { return std::max(0, options.threads - 2); }
  /// Takes one of the open streams for this connection (false when all are
  /// taken): no deadline for it any more, and `on_gone` is called if its
  /// client hangs up. close_stream() gives it back.
  bool open_stream(std::function<void()> on_gone);
  void close_stream() { streams.fetch_sub(1); }

  void stream(const std::shared_ptr<Session>& session, std::uint64_t from, std::uint64_t every,
              httplib::Response& res);
};

void HttpServer::Impl::route(const std::string& method, const std::string& pattern,
                             Handler handler) {
  for (auto& [p, methods] : routes) {
    if (p == pattern) {
      methods[method] = std::move(handler);
      return;
    }
  }
  routes.push_back({pattern, {{method, std::move(handler)}}});
}

void HttpServer::Impl::register_routes() {
  for (const auto& route_entry : routes) {
    // Named, not a structured binding: lambdas below capture them (clang 14
    // does not capture structured bindings).
    const std::string& pattern = route_entry.first;
    const auto& methods = route_entry.second;
    std::string allow;
    for (const auto& [m, h] : methods) allow += (allow.empty() ? "" : ", ") + m;
    if (methods.count("GET")) allow += ", HEAD";
    allow += ", OPTIONS";
    auto wrap = [this](const Handler& h) {
      return [h, this](const httplib::Request& req, httplib::Response& res) {
        guard->handling();
        try {
          h(req, res);
        } catch (...) {
          send_error(res);
        }
      };
    };
    auto refuse = [allow](const std::string& method) {
      return [allow, method](const httplib::Request& req, httplib::Response& res) {
        res.set_header("Allow", allow);
        send_json(res, 405, error_body(405, method + " not allowed on " + req.path +
                                                ": allowed " + allow));
      };
    };
    auto pick = [&](const char* method) {
      auto it = methods.find(method);
      return it != methods.end() ? wrap(it->second) : Handler(refuse(method));
    };
    std::map<std::string, Handler> all;
    for (const char* m : {"GET", "POST", "PUT", "PATCH", "DELETE"}) all[m] = pick(m);
    http.Get(pattern, all["GET"]);
    http.Post(pattern, all["POST"]);
    http.Put(pattern, all["PUT"]);
    http.Patch(pattern, all["PATCH"]);
    http.Delete(pattern, all["DELETE"]);
    dispatch_table.push_back({std::regex(pattern), std::move(all)});
    http.Options(pattern, [allow](const httplib::Request&, httplib::Response& res) {
      res.set_header("Allow", allow);
      res.status = 204;
    });
  }
}

bool HttpServer::Impl::dispatch(const httplib::Request& req, httplib::Response& res) const {
  for (const auto& [re, methods] : dispatch_table) {
    std::smatch m;
    if (!std::regex_match(req.path, m, re)) continue;
    auto it = methods.find(req.method);
    if (it == methods.end()) return false;
    httplib::Request copy = req;
    copy.matches = m;
    it->second(copy, res);
    return true;
  }
  return false;
}

void HttpServer::Impl::install_routes() {
  const AddRoute add = [this](const std::string& m, const std::string& p, Handler h) {
    route(m, p, std::move(h));
  };
  install_meta_routes(add, *presets, [this] {
    std::vector<std::string> out;
    for (std::string p : {sessions->save_problem(), phases->save_problem(), sweeps->save_problem()})
      if (!p.empty()) out.push_back(std::move(p));
    return out;
  });
  SessionRoutes context{*sessions, *renderer,
                        [this](const std::shared_ptr<Session>& session, std::uint64_t from,
                               std::uint64_t every, httplib::Response& res) {
                          stream(session, from, every, res);
                        },
                        [this] { return stopping.load(); }};
  install_session_routes(add, context);
  install_analysis_routes(add, *sessions, *analyses);
  install_movie_routes(
      add, MovieRoutes{sessions.get(), analyses.get(), [this] { return stopping.load(); }});
  install_frame_routes(add, FrameRoutes{sessions.get(), [this] { return stopping.load(); },
                                        [this](std::function<void()> on_gone) {
                                          return open_stream(std::move(on_gone));
                                        },
                                        [this] { close_stream(); }});
  install_phase_routes(add, *phases);
  install_sweep_routes(add, *sweeps);
}

bool HttpServer::Impl::open_stream(std::function<void()> on_gone) {
  if (streams.fetch_add(1) >= max_streams()) {
    streams.fetch_sub(1);
    return false;
  }
  guard->streaming();  // an open stream has no deadline
  guard->set_client_gone(std::move(on_gone));
  return true;
}

void HttpServer::Impl::stream(const std::shared_ptr<Session>& session, std::uint64_t from,
                              std::uint64_t every, httplib::Response& res) {
  // A client that goes frees its stream within a poll (0.25 s), not at the
  // next write: an idle session writes only a keepalive every 15 s, and a
  // closed tab held one of the few streams that long.
  auto gone = std::make_shared<std::atomic<bool>>(false);
  if (!open_stream([gone] { *gone = true; })) {
    // A refused stream frees its connection (and thread) at once, instead of
    // keeping it alive for the next request.
    res.set_header("Connection", "close");
    throw ApiError(503, "too many open streams (" + std::to_string(max_streams()) +
                            ", --threads - 2); close one or poll /occupation?since=K");
  }
  struct Cursor {
    std::uint64_t next = 0;
    std::uint64_t version = UINT64_MAX;
    std::size_t changes = 0;
    bool started = false;
    std::chrono::steady_clock::time_point last_write = std::chrono::steady_clock::now();
    std::vector<double> rows;
    std::string out;
  };
  auto cursor = std::make_shared<Cursor>();
  cursor->next = from;
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Accel-Buffering", "no");
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, session, cursor, every, gone](std::size_t, httplib::DataSink& sink) {
        Cursor& c = *cursor;
        if (*gone) return false;
        if (stopping || session->closed()) {
          sink.done();
          return true;
        }
        c.out.clear();
        if (!c.started) {
          c.out += "retry: 2000\n\n";
          c.started = true;
        }
        auto collect = [&] {
          const std::uint64_t version = session->version();
          if (version != c.version) {
            c.version = version;
            c.out += "event: status\ndata: " + session->status().dump() + "\n\n";
            const std::vector<LiveChange> changes = session->changes_since(0);
            if (changes.size() < c.changes) c.changes = 0;  // reset cleared them
            for (std::size_t i = c.changes; i < changes.size(); ++i) {
              const LiveChange& ch = changes[i];
              c.out += "event: change\ndata: " +
                       live_change_json(ch)
                           .dump() +
                       "\n\n";
            }
            c.changes = changes.size();
          }
          c.rows.clear();
          SeriesLayout layout;
          const std::uint64_t first = c.next;
          c.next = session->copy_rows(first, kRowsPerStreamWrite, c.rows, &layout);
          const std::size_t width = static_cast<std::size_t>(layout.width());
          for (std::uint64_t i = 0; i < c.rows.size() / width; ++i) {
            if ((first + i) % every != 0) continue;
            append_sse_sample(c.out, layout, first + i, c.rows.data() + i * width);
          }
        };
        collect();
        if (c.out.empty()) {
          // Nothing new: wait a little (never for the simulation), then look again.
          session->wait_for_news(c.next, c.version, kStreamPoll);
          if (*gone) return false;
          if (stopping || session->closed()) {
            sink.done();
            return true;
          }
          collect();
        }
        const auto now = std::chrono::steady_clock::now();
        if (c.out.empty() && now - c.last_write >= kStreamKeepalive) c.out = ": keepalive\n\n";
        if (c.out.empty()) return true;
        c.last_write = now;
        return sink.write(c.out.data(), c.out.size());
      },
      [this](bool) { close_stream(); });
}

namespace {

// httplib 0.11 compresses a response with Brotli at quality 11 (its default,
// with no setting) whenever the client accepts "br", as every browser does:
// a 6.8 MB occupation series took 24 s to send, and a SIGTERM waited for it.
// gzip (level 6) sends it in 0.37 s, 4.2x smaller (identity: 0.21 s). So
// "br" is taken out of the request's Accept-Encoding and httplib picks gzip
// when the client accepts it. httplib looks for "br" anywhere in the value,
// so a value that still holds it after the token is gone is dropped whole.
void without_brotli(httplib::Request& req) {
  auto [first, last] = req.headers.equal_range("Accept-Encoding");
  for (auto it = first; it != last; ++it) {
    std::string kept;
    std::istringstream in(it->second);
    for (std::string token; std::getline(in, token, ',');) {
      token = trim_blanks(token);
      if (token.empty() || trim_blanks(token.substr(0, token.find(';'))) == "br") continue;
      kept += (kept.empty() ? "" : ", ") + token;
    }
    it->second = kept.find("br") == std::string::npos ? kept : std::string();
  }
}

}  // namespace

HttpServer::HttpServer(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.web_root.empty()) options.web_root = default_web_root().string();
  if (options.presets_dir.empty()) options.presets_dir = default_presets_dir().string();
  impl_->options = std::move(options);
  Impl& s = *impl_;
  s.docs_dir = default_docs_dir();
  httplib::Server& http = s.http;

  s.presets = std::make_unique<PresetStore>(s.options.presets_dir);
  if (s.presets->names().empty()) {
    throw std::runtime_error("--presets " + s.options.presets_dir + ": no *.json presets there");
  }
  s.access.host = s.options.host;
  if (!s.options.token_file.empty())
    s.access.token = read_token_file(s.options.token_file);
  else if (!is_loopback_host(s.options.host))
    s.access.token = make_token();
  if (!s.options.data_dir.empty())
    s.data_lock = std::make_unique<DataDirLock>(s.options.data_dir, s.options.lock_wait_seconds);
  s.sessions =
      std::make_unique<SessionManager>(*s.presets, s.options.max_sessions, s.options.data_dir);
  s.renderer = std::make_unique<RenderWorker>();
  s.analyses = std::make_unique<AnalysisTasks>(
      s.options.analysis_seconds, static_cast<std::size_t>(s.options.analysis_mib) << 20);
  // An analysis or movie whose client hangs up is cancelled (the guard is
  // made below, before the first request).
  s.analyses->set_client_watch([&s](std::function<void()> gone) {
    if (s.guard) s.guard->set_client_gone(std::move(gone));
  });
  s.phases = std::make_unique<PhaseJobs>(*s.presets, s.options.data_dir);
  if (const int n = s.phases->restore_all(std::cerr); n > 0)
    std::cerr << "granserve: restored " << n << " phase diagram(s) from " << s.options.data_dir
              << "\n";
  s.sweeps = std::make_unique<SweepJobs>(*s.presets, s.options.data_dir);
  s.sweeps->set_disk_limit(s.options.max_disks);
  if (const int n = s.sweeps->restore_all(std::cerr); n > 0)
    std::cerr << "granserve: restored " << n << " sweep(s) from " << s.options.data_dir << "\n";

  s.sessions->set_limits(static_cast<std::uint64_t>(s.options.max_samples), s.options.max_disks,
                         static_cast<std::uint64_t>(s.options.max_series_mib) << 20);
  const int restored = s.sessions->restore_all(std::cerr);
  if (restored > 0) {
    std::cerr << "granserve: restored " << restored << " session(s) from "
              << s.options.data_dir << "\n";
  }
  if (s.sessions->size() == 0 && s.options.default_session != "none") {
    try {
      s.sessions->create({{"preset", s.options.default_session}});
    } catch (const std::exception& e) {
      throw std::runtime_error("--default-session " + s.options.default_session + ": " +
                               e.what());
    }
  }
  s.sessions->start_autosave(s.options.save_interval, std::cerr);

  // httplib's default socket options add SO_REUSEPORT, with which a second
  // granserve on a port in use starts too and the kernel splits the
  // connections between the two. SO_REUSEADDR alone only allows a restart
  // while old connections linger in TIME_WAIT.
  http.set_socket_options([&s](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, reinterpret_cast<void*>(&yes), sizeof(yes));
    s.listen_socket = sock;  // only the listening socket comes through here
  });
  http.set_payload_max_length(static_cast<std::size_t>(s.options.max_body_mib) << 20);
  http.set_keep_alive_timeout(2);
  // Slow clients are cut by the connection guard (server/http/connection_guard.h).
  s.guard = std::make_unique<ConnectionGuard>(s.options.threads, ConnectionLimits{});
  http.new_task_queue = [&s] { return s.guard->make_queue(); };
  http.set_logger([&s](const httplib::Request&, const httplib::Response&) { s.guard->answered(); });

  s.install_routes();
  s.register_routes();

  // The documentation, read-only, under /docs/ (request_screen.h's
  // is_docs_file names what; no symbolic link out of the docs dir): the
  // page links the reproduction, the API and the scripting guide.
  http.Get(R"(/docs/(.+))", [&s](const httplib::Request& req, httplib::Response& res) {
    serve_doc(s.docs_dir, req.path, res);
  });

  // Static files only from the web root; httplib rejects paths with "..",
  // and screen_request lets through only the page's own files.
  if (!http.set_mount_point("/", s.options.web_root)) {
    throw std::runtime_error("--web-root " + s.options.web_root + ": not a directory");
  }
  s.web_root_canonical = std::filesystem::canonical(s.options.web_root);

  // Before httplib reads a body: refuse what RFC 9112 says must be refused,
  // what would bypass --max-body-mib, and what is no file of the page
  // (screen_request); then route a POST, PUT or PATCH without
  // Content-Length, which httplib 0.11 would answer 400 before routing (such
  // a request has an empty body).
  http.set_pre_routing_handler([&s](const httplib::Request& req, httplib::Response& res) {
    s.guard->head_received();
    // httplib built the Request as a plain object; only this view is const.
    without_brotli(const_cast<httplib::Request&>(req));
    if (const std::optional<ApiError> refused = screen_request(req, s.web_root_canonical)) {
      send_json(res, refused->status(),
                error_body(refused->status(), refused->what(), refused->field()));
      res.set_header("Connection", "close");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (s.stopping && req.method != "GET" && req.method != "HEAD") {
      send_json(res, 503,
                error_body(503, "granserve is stopping: its sessions are being saved; nothing "
                                "more is accepted until it restarts"));
      res.set_header("Connection", "close");
      return httplib::Server::HandlerResponse::Handled;
    }
    bool token_from_query = false;
    if (const std::optional<ApiError> refused = check_access(req, s.access, token_from_query)) {
      send_json(res, refused->status(),
                error_body(refused->status(), refused->what(), refused->field()));
      if (refused->status() == 401) res.set_header("WWW-Authenticate", "Bearer");
      res.set_header("Connection", "close");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (token_from_query) {
      // The page's later calls carry the cookie; the routes skip the key
      // (check_query) and never read it.
      res.set_header("Set-Cookie", std::string(kTokenCookie) + "=" + s.access.token +
                                       "; HttpOnly; SameSite=Strict; Path=/");
    }
    const bool bodyless = (req.method == "POST" || req.method == "PUT" || req.method == "PATCH") &&
                          !req.has_header("Content-Length") &&
                          !req.has_header("Transfer-Encoding");
    if (bodyless && s.dispatch(req, res)) return httplib::Server::HandlerResponse::Handled;
    return httplib::Server::HandlerResponse::Unhandled;
  });

  http.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        try {
          std::rethrow_exception(std::move(ep));
        } catch (...) {
          send_error(res);
        }
      });

  http.set_error_handler([mib = s.options.max_body_mib](const httplib::Request& req,
                                                          httplib::Response& res) {
    if (res.status == 404 && res.body.empty()) {
      send_json(res, 404, error_body(404, "no route for " + req.method + " " + req.path));
    } else if (res.status == 413) {
      // httplib limits a body labelled as a form (curl -d's default) to 8
      // KiB, whatever --max-body-mib says: say which limit was hit.
      const std::string type = req.get_header_value("Content-Type");
      const std::size_t length =
          std::strtoull(req.get_header_value("Content-Length").c_str(), nullptr, 10);
      if (type.find("application/x-www-form-urlencoded") != std::string::npos &&
          length <= (static_cast<std::size_t>(mib) << 20)) {
        send_json(res, 413,
                  error_body(413, "a body labelled Content-Type: application/x-www-form-urlencoded "
                                  "(curl -d's default) is limited to 8 KiB; send JSON with "
                                  "-H 'Content-Type: application/json'"));
      } else {
        send_json(res, 413, error_body(413, "request body larger than " + std::to_string(mib) +
                                              " MiB (granserve --max-body-mib)"));
      }
    } else if (res.body.empty()) {
      send_json(res, res.status, error_body(res.status, "HTTP error " + std::to_string(res.status)));
    }
  });
}

HttpServer::~HttpServer() {
  stop();
  // Sessions, phase-diagram jobs and sweeps stop before the renderer and the
  // presets they may use.
  impl_->sessions.reset();
  impl_->phases.reset();
  impl_->sweeps.reset();
}

const std::string& HttpServer::token() const {
  return impl_->access.token;
}

const ServerOptions& HttpServer::options() const { return impl_->options; }
SessionManager& HttpServer::sessions() { return *impl_->sessions; }
int HttpServer::open_streams() const { return impl_->streams.load(); }

std::vector<std::pair<std::string, std::string>> HttpServer::routes() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [pattern, methods] : impl_->routes) {
    for (const auto& method : methods) out.emplace_back(method.first, pattern);
  }
  return out;
}
int HttpServer::max_streams() const { return impl_->max_streams(); }

int HttpServer::bind() {
  Impl& s = *impl_;
  if (s.options.port == 0) {
    s.port = s.http.bind_to_any_port(s.options.host.c_str());
  } else {
    s.port = s.http.bind_to_port(s.options.host.c_str(), s.options.port) ? s.options.port : -1;
  }
  if (s.port < 0) {
    throw std::runtime_error("cannot listen on " + s.options.host + ":" +
                             std::to_string(s.options.port) + " (address in use or invalid)");
  }
  // httplib 0.11 listens with a backlog of 5 (CPPHTTPLIB_LISTEN_BACKLOG,
  // compiled into Debian's library): under load the queue overflowed and
  // clients waited a retransmission (~1 s) or were reset. listen() again on
  // the listening socket raises the backlog (Linux keeps the socket).
  if (s.listen_socket >= 0) ::listen(s.listen_socket, kListenBacklog);
  s.guard->set_port(s.port);
  return s.port;
}

void HttpServer::listen() { impl_->http.listen_after_bind(); }

void HttpServer::stop() {
  if (!impl_) return;
  impl_->stopping = true;
  // Analyses in progress end at their next checkpoint (a 503), so that no
  // HTTP thread holds up the stop.
  if (impl_->analyses) impl_->analyses->cancel_all();
  if (impl_->http.is_running()) impl_->http.stop();
}

void HttpServer::wait_until_ready() const {
  // httplib 0.11 has no wait_until_ready(); is_running() turns true in listen.
  while (!impl_->http.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

SessionManager::SaveCount HttpServer::save_sessions() {
  impl_->sessions->pause_all();
  return impl_->sessions->save_all(std::cerr);
}

SessionManager::SaveCount HttpServer::save_and_stop() {
  impl_->stopping = true;  // from here on, writes are refused
  if (impl_->analyses) impl_->analyses->cancel_all();
  const SessionManager::SaveCount saved = save_sessions();
  stop();
  return saved;
}

}  // namespace gran
