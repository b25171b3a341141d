#include "server/http_server.h"

#include <thread>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

namespace {

// Runs a server on a free loopback port for the length of a test.
class ServerGuard {
 public:
  ServerGuard() : server_(options()) {
    port_ = server_.bind();
    thread_ = std::thread([this] { server_.listen(); });
    server_.wait_until_ready();
  }
  ~ServerGuard() {
    server_.stop();
    thread_.join();
  }
  httplib::Client client() const { return httplib::Client("127.0.0.1", port_); }

 private:
  static gran::ServerOptions options() {
    gran::ServerOptions o;
    o.port = 0;
    o.web_root = std::string(GRAN_SOURCE_DIR) + "/web";
    o.presets_dir = std::string(GRAN_SOURCE_DIR) + "/assets/presets";
    return o;
  }
  gran::HttpServer server_;
  int port_ = 0;
  std::thread thread_;
};

TEST(HttpServer, HealthAnswersOkWithVersion) {
  ServerGuard guard;
  auto res = guard.client().Get("/api/health");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  const auto body = nlohmann::json::parse(res->body);
  EXPECT_EQ(body["status"], "ok");
  EXPECT_EQ(body["version"], gran::granserve_version());
}

TEST(HttpServer, ServesTheIndexPage) {
  ServerGuard guard;
  auto res = guard.client().Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->body.find("granserve"), std::string::npos);
}

TEST(HttpServer, UnknownRouteIsJson404) {
  ServerGuard guard;
  auto res = guard.client().Get("/api/nothing-here");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  const auto body = nlohmann::json::parse(res->body);
  EXPECT_EQ(body["error"]["code"], 404);
}

TEST(HttpServer, NoEscapeFromTheWebRoot) {
  ServerGuard guard;
  auto res = guard.client().Get("/../CMakeLists.txt");
  ASSERT_TRUE(res);
  EXPECT_NE(res->status, 200);
  res = guard.client().Get("/%2e%2e/CMakeLists.txt");
  ASSERT_TRUE(res);
  EXPECT_NE(res->status, 200);
}

}  // namespace
