#include "server/http/http_server.h"

#include "server/cli/cli.h"
#include "server/http/server_options.h"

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

TEST(ServerOptions, MaxBodyMibIsReadAndBounded) {
  bool help = false;
  EXPECT_EQ(gran::parse_server_options({}, help).max_body_mib, 64);
  EXPECT_EQ(gran::parse_server_options({"--max-body-mib", "8"}, help).max_body_mib, 8);
  for (const char* bad : {"0", "4097", "1.5", "lots"}) {
    try {
      gran::parse_server_options({"--max-body-mib", bad}, help);
      ADD_FAILURE() << "--max-body-mib " << bad << " was accepted";
    } catch (const gran::UsageError& e) {
      EXPECT_NE(e.message.find("--max-body-mib"), std::string::npos) << e.message;
      EXPECT_NE(e.message.find("from 1 to 4096"), std::string::npos) << e.message;
    }
  }
}

}  // namespace
