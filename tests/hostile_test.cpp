// Hostile and careless clients (the hardening issue): each test is one class
// of defect, tried with several payloads of the class, and failed before its
// fix. The server must answer a JSON 4xx naming the problem, and stay up.
#include <gtest/gtest.h>

#include <string>

#include "api_test_support.h"
#include "server/json_reader.h"

namespace gran_test {
namespace {

std::string nested(const std::string& open, const std::string& leaf, const std::string& close,
                   int depth) {
  std::string s;
  s.reserve(depth * (open.size() + close.size()) + leaf.size());
  for (int i = 0; i < depth; ++i) s += open;
  s += leaf;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

// Class 1: deep nesting. 1e5 levels crashed the server (stack overflow in
// merge_patch and dump) on every body-taking route.
TEST(Hostile, DeeplyNestedBodiesAreRefusedByTheDepthLimit) {
  ServerGuard g;
  const std::string id = create(g, {{"preset", "panels4-C"}});
  const std::vector<std::string> bodies = {
      nested("{\"a\":", "1", "}", 100000),
      nested("[", "1", "]", 100000),
      "{\"cycles\":" + nested("[", "1", "]", 50000) + "}",
      "{\"config\":" + nested("{\"box\":", "{}", "}", 5000) + "}",
  };
  const std::vector<std::pair<std::string, std::string>> routes = {
      {"POST", "/api/sessions"},
      {"POST", "/api/phase-diagrams"},
      {"POST", "/api/sessions/" + id + "/run"},
      {"PATCH", "/api/sessions/" + id + "/config"},
  };
  for (const auto& [method, path] : routes) {
    for (const std::string& body : bodies) {
      SCOPED_TRACE(method + " " + path + " " + body.substr(0, 20));
      httplib::Client c = g.client();
      const Reply r = to_reply(method == "POST" ? c.Post(path, body, "application/json")
                                                : c.Patch(path, body, "application/json"));
      expect_error(r, 400);
      EXPECT_NE(r.text.find("nested deeper than"), std::string::npos) << r.text.substr(0, 300);
    }
  }
  EXPECT_EQ(get(g, "/api/health").status, 200);
}

// Class 4: numbers a double cannot hold gave 500 "out_of_range.406".
TEST(Hostile, NumbersOutOfTheRangeOfADoubleAre400) {
  ServerGuard g;
  const std::string big(400, '9');
  const std::vector<std::string> bodies = {
      "{\"config\": {\"drive\": {\"frequency\": 1e999}}}",
      "{\"config\": {\"box\": {\"width\": -1e400}}}", "{\"seed\": " + big + "}",
      "{\"config\": {\"species\": [{\"count\": " + big + "}]}}"};
  for (const std::string& body : bodies) {
    SCOPED_TRACE(body.substr(0, 60));
    const Reply r = post(g, "/api/sessions", body);
    expect_error(r, 400);
    EXPECT_NE(r.text.find("range"), std::string::npos) << r.text;
  }
}

// The depth limit itself: the deepest document granserve writes (a saved
// state) is far inside it; one level past it is refused.
TEST(Hostile, ParseJsonTextTakesDocumentsUpToTheLimit) {
  using gran::kMaxJsonDepth;
  using gran::parse_json_text;
  EXPECT_NO_THROW(parse_json_text(nested("[", "1", "]", kMaxJsonDepth), "x"));
  EXPECT_THROW(parse_json_text(nested("[", "1", "]", kMaxJsonDepth + 1), "x"), gran::FieldError);
  try {
    parse_json_text("{\"a\": 1e999}", "body");
    FAIL();
  } catch (const gran::FieldError& e) {
    EXPECT_NE(std::string(e.what()).find("body: a number out of the range"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace gran_test
