// granserve's HTTP front: routes of the REST API and the static web root.
#pragma once

#include <memory>
#include <string>

#include "server/server_options.h"

namespace gran {

class HttpServer {
 public:
  explicit HttpServer(ServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds host:port (port 0 picks a free one); returns the bound port.
  /// Throws std::runtime_error naming the address when it cannot bind.
  int bind();
  /// Serves until stop(); call after bind().
  void listen();
  /// Thread-safe; makes listen() return.
  void stop();
  /// Blocks until listen() is serving requests.
  void wait_until_ready() const;

  const ServerOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The version string reported by /api/health.
const char* granserve_version();

}  // namespace gran
