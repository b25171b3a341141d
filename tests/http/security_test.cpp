// Who may drive granserve (server/http/access_policy.h, docs/api.md
// "Security"): no web page of another origin or name, JSON bodies only, and
// off loopback a token on every request. Each of these was obeyed before: a
// cross-site text/plain POST reset a session, a form POST created one,
// "Host: attacker.example" was served, --host 0.0.0.0 served anyone.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "server/http/access_policy.h"
#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;

Reply send(const ServerGuard& g, const std::string& method, const std::string& path,
           const httplib::Headers& headers, const std::string& body = "",
           const std::string& type = "application/json") {
  httplib::Client c = g.client();
  if (method == "GET") return to_reply(c.Get(path.c_str(), headers));
  if (method == "DELETE") return to_reply(c.Delete(path.c_str(), headers));
  return to_reply(c.Post(path.c_str(), headers, body, type.c_str()));
}

std::size_t session_count(const ServerGuard& g) {
  return get(g, "/api/sessions").body["sessions"].size();
}

TEST(Security, ACrossSitePageCannotDriveTheServer) {
  ServerGuard g;
  const std::string own = "http://127.0.0.1:" + std::to_string(g.port());
  // A form on another site: form-encoded, with the site's Origin.
  Reply r = send(g, "POST", "/api/sessions", {{"Origin", "https://evil.example"}},
                 "preset=snapshot", "application/x-www-form-urlencoded");
  expect_error(r, 403, "Origin");
  // fetch(..., {mode: 'no-cors', body: '{...}'}) sends text/plain.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"cycles", 2}}).status, 200);
  wait_until_stopped(g, "s1");
  r = send(g, "POST", "/api/sessions/s1/reset", {{"Origin", "https://evil.example"}}, "{}",
           "text/plain");
  expect_error(r, 403, "Origin");
  EXPECT_GT(get(g, "/api/sessions/s1").body["cycle"].get<double>(), 0.0) << "not reset";
  // An empty form POST from a browser that names no origin at all.
  r = send(g, "POST", "/api/sessions/s1/reset", {}, "", "application/x-www-form-urlencoded");
  expect_error(r, 415, "Content-Type");
  EXPECT_GT(get(g, "/api/sessions/s1").body["cycle"].get<double>(), 0.0) << "not reset";
  // A browser that sends no Origin still says where the request comes from.
  r = send(g, "DELETE", "/api/sessions/s1",
           {{"Sec-Fetch-Site", "cross-site"}, {"Sec-Fetch-Mode", "cors"}});
  expect_error(r, 403, "Sec-Fetch-Site");
  r = send(g, "POST", "/api/sessions", {{"Sec-Fetch-Site", "same-site"}},
           R"({"preset": "snapshot"})");
  expect_error(r, 403, "Sec-Fetch-Site");
  // "null" (a sandboxed frame, a file:// page) is not the server's origin.
  r = send(g, "POST", "/api/sessions", {{"Origin", "null"}}, R"({"preset": "snapshot"})");
  expect_error(r, 403, "Origin");
  EXPECT_EQ(session_count(g), 1u);
  // The page itself: same origin, JSON. A link followed from elsewhere (a
  // navigation) still opens a GET.
  r = send(g, "POST", "/api/sessions", {{"Origin", own}, {"Sec-Fetch-Site", "same-origin"}},
           R"({"preset": "snapshot"})");
  EXPECT_EQ(r.status, 201) << r.text;
  r = send(g, "GET", "/api/openapi.json",
           {{"Sec-Fetch-Site", "cross-site"}, {"Sec-Fetch-Mode", "navigate"}});
  EXPECT_EQ(r.status, 200);
}

TEST(Security, OnLoopbackOnlyLoopbackNamesAreServed) {
  ServerGuard g;
  const std::string port = std::to_string(g.port());
  // DNS rebinding: a page at attacker.example:PORT, its name now resolving
  // to 127.0.0.1, names itself in Host (and is its own origin).
  Reply r = send(g, "GET", "/api/sessions", {{"Host", "attacker.example:" + port}});
  expect_error(r, 403, "Host");
  r = send(g, "POST", "/api/sessions",
           {{"Host", "attacker.example:" + port}, {"Origin", "http://attacker.example:" + port}},
           R"({"preset": "snapshot"})");
  expect_error(r, 403, "Host");
  for (const std::string& host :
       {"localhost:" + port, "127.0.0.1:" + port, "[::1]:" + port, std::string("127.1.2.3")}) {
    EXPECT_EQ(send(g, "GET", "/api/health", {{"Host", host}}).status, 200) << host;
  }
  EXPECT_EQ(session_count(g), 1u);
}

// Off loopback (and on it with --token-file) every request carries the
// token; the first visit with ?token= sets the cookie the page then sends.
TEST(Security, ATokenIsRequiredWhenAsked) {
  TempDir dir("token");
  const std::string token = "s3cret-token-0123456789";
  std::ofstream(dir.path() / "token") << token << "\n";
  gran::ServerOptions o = test_options();
  o.token_file = (dir.path() / "token").string();
  ServerGuard g(o);
  EXPECT_EQ(g.server().token(), token);
  Reply r = get(g, "/api/health");
  expect_error(r, 401, "token");
  EXPECT_EQ(get(g, "/").status, 401);
  expect_error(
      send(g, "GET", "/api/sessions", {{"Authorization", "Bearer wrong-token-0123456789"}}), 401);
  EXPECT_EQ(send(g, "GET", "/api/sessions", {{"Authorization", "Bearer " + token}}).status, 200);
  // The page's first visit: the query's token is taken off (no route sees
  // an unknown key) and a cookie set.
  httplib::Client c = g.client();
  auto first = c.Get(("/?token=" + token).c_str());
  ASSERT_TRUE(first);
  EXPECT_EQ(first->status, 200);
  const std::string cookie = first->get_header_value("Set-Cookie");
  EXPECT_NE(cookie.find("granserve_token=" + token), std::string::npos) << cookie;
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
  EXPECT_EQ(send(g, "GET", "/api/sessions?token=" + token, {}).status, 200);
  EXPECT_EQ(send(g, "GET", "/api/sessions", {{"Cookie", "x=1; granserve_token=" + token}}).status,
            200);
  expect_error(send(g, "GET", "/api/sessions", {{"Cookie", "granserve_token=" + token + "x"}}),
               401);
}

TEST(Security, OffLoopbackATokenIsMadeAndRequired) {
  gran::ServerOptions o = test_options();
  o.host = "0.0.0.0";
  ServerGuard g(o);
  const std::string token = g.server().token();
  EXPECT_EQ(token.size(), 32u);
  EXPECT_EQ(token.find_first_not_of("0123456789abcdef"), std::string::npos) << token;
  expect_error(get(g, "/api/sessions"), 401, "token");
  EXPECT_EQ(send(g, "GET", "/api/sessions", {{"Authorization", "Bearer " + token}}).status, 200);
  EXPECT_FALSE(gran::is_loopback_host("0.0.0.0"));
  EXPECT_TRUE(gran::is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(gran::is_loopback_host("localhost"));
  EXPECT_TRUE(gran::is_loopback_host("::1"));
}

TEST(Security, AShortOrOddTokenFileIsRefused) {
  TempDir dir("token-bad");
  std::ofstream(dir.path() / "short") << "abc\n";
  std::ofstream(dir.path() / "odd") << "0123456789abcdef;x\n";
  for (const char* name : {"short", "odd", "missing"}) {
    try {
      (void)gran::read_token_file((dir.path() / name).string());
      ADD_FAILURE() << name << " was taken";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("--token-file"), std::string::npos) << e.what();
    }
  }
}

TEST(Security, HostPartsAreReadAsBrowsersWriteThem) {
  EXPECT_EQ(gran::host_part("Localhost:8080"), "localhost");
  EXPECT_EQ(gran::host_part("[::1]:8080"), "::1");
  EXPECT_EQ(gran::host_part("127.0.0.1"), "127.0.0.1");
  EXPECT_EQ(gran::host_part(" attacker.example "), "attacker.example");
}

}  // namespace
