#include "server/http_server.h"

#include <filesystem>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/presets.h"

#ifndef GRAN_VERSION
#define GRAN_VERSION "0.0.0"
#endif

namespace gran {

namespace {

using nlohmann::json;

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

json error_body(int status, const std::string& message, const std::string& field = "") {
  json err = {{"code", status}, {"message", message}};
  err["field"] = field.empty() ? json(nullptr) : json(field);
  return {{"error", err}};
}

}  // namespace

const char* granserve_version() { return GRAN_VERSION; }

struct HttpServer::Impl {
  ServerOptions options;
  httplib::Server http;
  int port = -1;
};

HttpServer::HttpServer(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.web_root.empty()) options.web_root = default_web_root().string();
  if (options.presets_dir.empty()) options.presets_dir = default_presets_dir().string();
  impl_->options = std::move(options);
  httplib::Server& http = impl_->http;

  http.set_payload_max_length(1 << 20);
  http.new_task_queue = [threads = impl_->options.threads] {
    return new httplib::ThreadPool(static_cast<std::size_t>(threads));
  };

  http.Get("/api/health", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, {{"status", "ok"}, {"version", granserve_version()}});
  });

  // Static files only from the web root; httplib rejects paths with "..".
  if (!http.set_mount_point("/", impl_->options.web_root)) {
    throw std::runtime_error("--web-root " + impl_->options.web_root + ": not a directory");
  }

  http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (res.status == 404) {
      send_json(res, 404, error_body(404, "no route for " + req.method + " " + req.path));
    } else if (res.status == 413) {
      send_json(res, 413, error_body(413, "request body larger than 1 MiB"));
    } else if (res.body.empty()) {
      send_json(res, res.status, error_body(res.status, "HTTP error " + std::to_string(res.status)));
    }
  });
}

HttpServer::~HttpServer() { stop(); }

const ServerOptions& HttpServer::options() const { return impl_->options; }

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
  return s.port;
}

void HttpServer::listen() { impl_->http.listen_after_bind(); }

void HttpServer::stop() {
  if (impl_ && impl_->http.is_running()) impl_->http.stop();
}

void HttpServer::wait_until_ready() const {
  // httplib 0.11 has no wait_until_ready(); is_running() turns true in listen.
  while (!impl_->http.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

}  // namespace gran
