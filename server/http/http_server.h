// granserve's HTTP front: routes of the REST API (docs/api.md,
// /api/openapi.json) and the static web root.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "server/http/server_options.h"
#include "server/sessions/session_manager.h"

namespace gran {

class SessionManager;

class HttpServer {
 public:
  /// Loads the presets, restores the sessions of options.data_dir and, when
  /// none came back, creates the default session (options.default_session).
  /// Throws std::runtime_error naming a bad directory or preset.
  explicit HttpServer(ServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds host:port (port 0 picks a free one); returns the bound port.
  /// Throws std::runtime_error naming the address when it cannot bind.
  int bind();
  /// Serves until stop(); call after bind().
  void listen();
  /// Thread-safe; makes listen() return (open streams end within ~0.3 s).
  void stop();
  /// Blocks until listen() is serving requests.
  void wait_until_ready() const;
  /// Pauses every session and writes it to options.data_dir (no-op without
  /// one); returns how many were saved and how many could not be (their last
  /// saved copies are kept). Call after listen() returned.
  SessionManager::SaveCount save_sessions();
  /// The orderly stop of a signal: refuses every request but GET and HEAD
  /// (503), saves the sessions while the port stays open (a successor that
  /// binds it meanwhile fails, and one on the same data dir waits for its
  /// lock), then stop(). Thread-safe; returns what save_sessions() did.
  SessionManager::SaveCount save_and_stop();

  const ServerOptions& options() const;
  /// The token every request must carry (access_policy.h); empty: none.
  const std::string& token() const;
  /// Every route served, as (method, regex pattern) pairs in the order they
  /// were added (tests hold docs/openapi.json to it).
  std::vector<std::pair<std::string, std::string>> routes() const;
  SessionManager& sessions();
  /// Streams open now (each holds one HTTP thread).
  int open_streams() const;
  /// Most streams served at once: threads - 2 (the rest keep the API usable).
  int max_streams() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The version string reported by /api/health.
const char* granserve_version();

/// The OpenAPI 3 document served at /api/openapi.json (docs/openapi.json).
const char* openapi_json_text();

}  // namespace gran
