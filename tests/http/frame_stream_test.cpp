// GET /api/sessions/{id}/frames (server/http/frame_routes.cpp): the MJPEG
// stream the page watches, live and replayed from a cycle; and the
// scrubber's picture, GET .../snapshot.png?cycle=. Every part is decoded
// back with libjpeg.
#include <cstddef>
#include <cstdio>
// jpeglib.h needs size_t and FILE declared before it.
#include <jpeglib.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/api_test_support.h"

namespace {

using namespace gran_test;

struct Part {
  double cycle = NAN;
  std::string jpeg;
};

/// The parts of a multipart/x-mixed-replace body, as far as they are whole.
std::vector<Part> parse_parts(const std::string& body) {
  std::vector<Part> parts;
  std::size_t at = 0;
  for (;;) {
    const std::size_t start = body.find("--granserve-frame\r\n", at);
    if (start == std::string::npos) break;
    const std::size_t head_end = body.find("\r\n\r\n", start);
    if (head_end == std::string::npos) break;
    const std::string head = body.substr(start, head_end - start);
    const std::size_t len_at = head.find("Content-Length: ");
    const std::size_t cycle_at = head.find("X-Cycle: ");
    if (len_at == std::string::npos || cycle_at == std::string::npos) break;
    const std::size_t length = std::stoul(head.substr(len_at + 16));
    if (head_end + 4 + length + 2 > body.size()) break;
    parts.push_back({std::stod(head.substr(cycle_at + 9)), body.substr(head_end + 4, length)});
    EXPECT_EQ(body.substr(head_end + 4 + length, 2), "\r\n") << "a part ends with CRLF";
    at = head_end + 4 + length + 2;
  }
  return parts;
}

/// Width and height of a JPEG, decoded whole; nullopt when libjpeg refuses it.
std::optional<std::pair<int, int>> decode_jpeg(const std::string& bytes) {
  if (bytes.size() < 4 || static_cast<unsigned char>(bytes[0]) != 0xFF ||
      static_cast<unsigned char>(bytes[1]) != 0xD8) {
    return std::nullopt;
  }
  jpeg_decompress_struct cinfo{};
  jpeg_error_mgr err{};
  cinfo.err = jpeg_std_error(&err);
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  if (jpeg_read_header(&cinfo, TRUE) != JPEG_HEADER_OK) {
    jpeg_destroy_decompress(&cinfo);
    return std::nullopt;
  }
  jpeg_start_decompress(&cinfo);
  std::vector<unsigned char> row(static_cast<std::size_t>(cinfo.output_width) *
                                 cinfo.output_components);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW r = row.data();
    jpeg_read_scanlines(&cinfo, &r, 1);
  }
  const std::pair<int, int> size{static_cast<int>(cinfo.output_width),
                                 static_cast<int>(cinfo.output_height)};
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return size;
}

/// Reads `path` until `parts` whole parts came or the body ended; returns
/// the body read and the status.
std::pair<int, std::string> read_stream(const ServerGuard& g, const std::string& path,
                                        std::size_t parts) {
  std::string body;
  httplib::Client c = g.client();
  int status = 0;
  auto res = c.Get(
      path.c_str(),
      [&](const httplib::Response& r) {
        status = r.status;
        return true;
      },
      [&](const char* data, std::size_t n) {
        body.append(data, n);
        return parse_parts(body).size() < parts;
      });
  (void)res;  // a receiver that stops makes the result an error: the body is what counts
  return {status, body};
}

void run_cycles(const ServerGuard& g, const std::string& id, double cycles) {
  ASSERT_EQ(post(g, "/api/sessions/" + id + "/run", json{{"cycles", cycles}}).status, 200);
  EXPECT_EQ(wait_until_stopped(g, id)["state"], "finished");
}

TEST(FrameStream, LiveFramesFollowARunningSession) {
  ServerGuard g;
  // Watch mode at real time: the session moves ~47 cycles a wall second.
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"pace", 1.0}}).status, 200);
  const auto [status, body] = read_stream(g, "/api/sessions/s1/frames?width=200&height=300", 12);
  EXPECT_EQ(status, 200);
  const std::vector<Part> parts = parse_parts(body);
  ASSERT_GE(parts.size(), 12U);
  for (const Part& p : parts) {
    const auto size = decode_jpeg(p.jpeg);
    ASSERT_TRUE(size.has_value());
    EXPECT_EQ(size->first, 200);
    EXPECT_EQ(size->second, 300);
  }
  for (std::size_t k = 1; k < parts.size(); ++k) EXPECT_GE(parts[k].cycle, parts[k - 1].cycle);
  // A live picture is sent when the state changed (or once a second): 12
  // pictures of a running session span some of its motion.
  EXPECT_GT(parts.back().cycle, parts.front().cycle);
}

TEST(FrameStream, AReplayShowsTheCyclesAskedAndEnds) {
  ServerGuard g;
  run_cycles(g, "s1", 60);
  const auto [status, body] =
      read_stream(g, "/api/sessions/s1/frames?from=10&to=20&every=2.5&width=64&height=96", 1000);
  EXPECT_EQ(status, 200);
  const std::vector<Part> parts = parse_parts(body);
  // 10, 12.5, ..., 20: five pictures, then the stream ends by itself.
  ASSERT_EQ(parts.size(), 5U) << body.size();
  for (std::size_t k = 0; k < parts.size(); ++k) {
    // A replay stops a hair (1e-9 of the cycle) past its target.
    EXPECT_NEAR(parts[k].cycle, 10.0 + 2.5 * static_cast<double>(k), 1e-6);
    ASSERT_TRUE(decode_jpeg(parts[k].jpeg).has_value());
  }
}

TEST(FrameStream, PaceSetsTheReplaysStep) {
  ServerGuard g;
  run_cycles(g, "s1", 30);
  httplib::Client c = g.client();
  std::string headers_every;
  auto res = c.Get(
      "/api/sessions/s1/frames?from=0&to=1&pace=0.5&fps=20",
      [&](const httplib::Response& r) {
        headers_every = r.get_header_value("X-Frame-Every");
        return true;
      },
      [](const char*, std::size_t) { return false; });  // the headers are enough
  (void)res;
  const double frequency = get(g, "/api/sessions/s1").body["config"]["drive"]["frequency"];
  // pace 0.5 at 20 pictures a second: 0.025 simulated seconds a picture.
  EXPECT_NEAR(std::stod(headers_every), 0.5 * frequency / 20.0, 1e-12);
}

TEST(FrameStream, ANewStreamOfTheSessionEndsTheOldOne) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"pace", 1.0}}).status, 200);
  std::string first_body;
  std::thread first([&] {
    httplib::Client c = g.client();
    auto res =
        c.Get("/api/sessions/s1/frames?width=32&height=32", [&](const char* data, std::size_t n) {
          first_body.append(data, n);
          return true;  // reads until the server ends it
        });
    (void)res;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto [status, body] = read_stream(g, "/api/sessions/s1/frames?width=32&height=32", 3);
  EXPECT_EQ(status, 200);
  EXPECT_GE(parse_parts(body).size(), 3U);
  first.join();  // it ended: the test would hang otherwise (ctest's timeout)
  EXPECT_FALSE(parse_parts(first_body).empty());
}

TEST(FrameStream, AClosedClientGivesItsStreamBack) {
  ServerGuard g;
  ASSERT_EQ(post(g, "/api/sessions/s1/run", json{{"pace", 1.0}}).status, 200);
  for (int k = 0; k < 2 * g.server().max_streams(); ++k) {
    const auto [status, body] = read_stream(g, "/api/sessions/s1/frames?width=32&height=32", 1);
    ASSERT_EQ(status, 200) << "stream " << k << ": " << body.substr(0, 200);
  }
  // The last reader hung up too: its stream ends at its next write.
  for (int k = 0; k < 100 && g.server().open_streams() > 0; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(g.server().open_streams(), 0);
}

// A paused session's stream writes once a second; a client that goes frees
// its stream at the watchdog's look, before that write.
TEST(FrameStream, AClientThatGoesFromAPausedSessionFreesItsStream) {
  ServerGuard g;
  run_cycles(g, "s1", 5);
  {
    const auto [status, body] = read_stream(g, "/api/sessions/s1/frames?width=32&height=32", 1);
    ASSERT_EQ(status, 200);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (g.server().open_streams() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(g.server().open_streams(), 0);
}

// SIGTERM never waits for a watcher: open live and replay streams end when
// the server stops (their threads see the stop flag between pictures).
TEST(FrameStream, StopEndsOpenStreamsPromptly) {
  auto g = std::make_unique<ServerGuard>();
  run_cycles(*g, "s1", 30);
  RawClient live(g->port(), stream_request("/api/sessions/s1/frames?width=32&height=32"));
  RawClient replay(g->port(),
                   stream_request("/api/sessions/s1/frames?from=0&every=0.001&width=32&height=32"));
  ASSERT_NE(live.read_some().find("200"), std::string::npos);
  ASSERT_NE(replay.read_some().find("200"), std::string::npos);
  const auto t0 = std::chrono::steady_clock::now();
  g->stop();
  // A picture (ms) and the provider's 1 s wait at most; the replay alone
  // (30000 pictures) would take 20 minutes.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

TEST(FrameStream, BadParametersAreRefusedByName) {
  ServerGuard g;
  run_cycles(g, "s1", 20);
  const struct {
    const char* query;
    int status;
    const char* field;
  } cases[] = {
      {"fps=0", 400, "fps"},
      {"fps=61", 400, "fps"},
      {"width=8", 400, "width"},
      {"height=5000", 400, "height"},
      {"crop=top", 400, "crop"},
      {"quality=101", 400, "quality"},
      {"every=1", 400, "every"},
      {"to=3", 400, "to"},
      {"from=0&pace=0", 400, "pace"},
      {"from=0&every=0", 400, "every"},
      {"from=0&every=1&pace=1", 400, "every"},
      {"from=-1", 400, "from"},
      {"from=1e6", 409, "from"},
      {"from=10&to=5", 400, "to"},
      {"colour=red", 400, ""},
  };
  for (const auto& c : cases) {
    const Reply r = get(g, std::string("/api/sessions/s1/frames?") + c.query);
    expect_error(r, c.status, c.field);
  }
  expect_error(get(g, "/api/sessions/nope/frames"), 404);
  const std::string mf = create(g, json{{"preset", "mft_solut-A"}});
  expect_error(get(g, "/api/sessions/" + mf + "/frames"), 409);
}

TEST(SnapshotReplay, TheScrubbersPictureIsTheStateAtItsCycle) {
  ServerGuard g;
  run_cycles(g, "s1", 40);
  const Reply r = get(g, "/api/sessions/s1/snapshot.png?cycle=12.5&width=64&height=96");
  ASSERT_EQ(r.status, 200) << r.text.substr(0, 200);
  EXPECT_EQ(r.text.substr(1, 3), "PNG");
  const auto cycle = r.headers.find("X-Snapshot-Cycle");
  ASSERT_NE(cycle, r.headers.end());
  EXPECT_NEAR(std::stod(cycle->second), 12.5, 1e-6);  // a hair past, as a replay stops
  expect_error(get(g, "/api/sessions/s1/snapshot.png?cycle=1e6"), 409, "cycle");
  expect_error(get(g, "/api/sessions/s1/snapshot.png?cycle=x"), 400, "cycle");
  expect_error(get(g, "/api/sessions/s1/snapshot.png?crop=lid"), 400, "crop");
}

}  // namespace
