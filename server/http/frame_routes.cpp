// GET /api/sessions/{id}/frames (docs/api.md): the session as a stream of
// JPEG pictures, multipart/x-mixed-replace (MJPEG: an <img> shows it as it
// comes), for watching the grains move.
//
// Two sources:
//   live    the session's own state, a picture every 1/fps s while it
//           changes (once a second while it does not, so that a client
//           that went is noticed); with the session's watch mode (pace)
//           the grains move at the speed it says;
//   replay  ?from=CYCLE: the stored run replayed from there by a fresh
//           engine (server/sessions/replay.h, as the movie does), ?every
//           cycles a picture (default: ?pace simulated seconds per wall
//           second, 1 by default: real time), to ?to or the run's end,
//           where the stream ends. This is the page's scrubber playing.
//
// Each stream has a thread of its own that makes the pictures (OSMesa
// context and all; HTTP threads never render) and hands the newest to the
// HTTP thread, which writes it: a slow client gets fewer pictures, never a
// growing queue. A session has at most one stream: a new one ends the one
// before (a page that moves its scrubber opens a new stream each time), and
// the streams count against the server's bound on open streams (--threads -
// 2, shared with the occupation streams). A stream ends when its client
// goes, its session is deleted or the server stops.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/util/format.h"
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/routes.h"
#include "server/render/jpeg.h"
#include "server/render/renderer.h"
#include "server/sessions/replay.h"
#include "server/sessions/session.h"
#include "server/sessions/session_manager.h"

namespace gran {

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kDefaultFps = 25;
constexpr int kMaxFps = 60;
constexpr int kDefaultWidth = 480;
constexpr int kDefaultHeight = 640;
/// Large enough for a projector, small enough that 25 pictures a second
/// stay within one core's rendering.
constexpr int kMaxFrameSize = 1920;
constexpr int kDefaultQuality = 80;
/// An unchanged live picture is sent again this often (a hang-up shows
/// only on a write).
constexpr std::chrono::seconds kIdleResend{1};
constexpr const char* kBoundary = "granserve-frame";

struct FrameSpec {
  int fps = kDefaultFps;
  int width = kDefaultWidth, height = kDefaultHeight;
  int quality = kDefaultQuality;
  bool bed = false;  // crop to the bed (bed_top())
  bool replay = false;
  double from = 0.0, to = 0.0, every = 0.0;
};

/// One open stream: the producer thread and the newest picture it made.
struct FrameStream {
  std::mutex mu;
  std::condition_variable cv;
  std::string part;        // the newest multipart part, headers and all
  std::uint64_t made = 0;  // parts made so far
  bool finished = false;   // no more parts: the replay's end, or a failure
  std::atomic<bool> stop{false};
  std::thread producer;

  void publish(std::string p) {
    {
      std::lock_guard lock(mu);
      part = std::move(p);
      ++made;
    }
    cv.notify_all();
  }
  void finish() {
    {
      std::lock_guard lock(mu);
      finished = true;
    }
    cv.notify_all();
  }
  void halt() {
    stop = true;
    cv.notify_all();
    if (producer.joinable()) producer.join();
  }
};

/// `view_top`: 0 for the whole box, else where the cropped view ends.
std::string make_part(const Snapshot& s, const FrameSpec& spec, double view_top) {
  const RgbImage image = render_snapshot_rgb(s, spec.width, spec.height, "", view_top);
  const std::string jpeg = encode_jpeg(image, spec.quality);
  std::string part = std::string("--") + kBoundary + "\r\nContent-Type: image/jpeg\r\n";
  part += "Content-Length: " + std::to_string(jpeg.size()) + "\r\n";
  part += "X-Cycle: " + shortest(s.cycle) + "\r\nX-Time: " + shortest(s.t) + "\r\n\r\n";
  part += jpeg;
  part += "\r\n";
  return part;
}

/// The producer's loop: a picture every 1/fps s of wall time.
void produce(FrameStream& stream, const std::shared_ptr<Session>& session, FrameSpec spec,
             std::optional<RunRecord> record, const std::function<bool()>& server_stopping) {
  const auto stopped = [&] { return stream.stop.load() || server_stopping() || session->closed(); };
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / spec.fps));
  try {
    std::unique_ptr<Replay> replay;
    if (record) replay = std::make_unique<Replay>(std::move(*record), stopped);
    double last_cycle = NAN, last_t = NAN;
    double view_top = 0.0;
    Clock::time_point last_sent{};
    auto next = Clock::now();
    for (std::int64_t k = 0; !stopped(); ++k) {
      std::optional<Snapshot> snap;
      if (replay) {
        const double cycle = spec.from + static_cast<double>(k) * spec.every;
        if (cycle > spec.to + 1e-9) break;
        snap = replay->at(std::min(cycle, spec.to));
      } else {
        snap = session->snapshot();
        if (snap->cycle == last_cycle && snap->t == last_t &&
            Clock::now() - last_sent < kIdleResend) {
          snap.reset();  // unchanged: nothing new to show yet
        }
      }
      if (snap) {
        last_cycle = snap->cycle;
        last_t = snap->t;
        last_sent = Clock::now();
        // Cropped to the bed: the highest view yet, so that the picture does
        // not jump with every grain thrown up.
        if (spec.bed) view_top = std::max(view_top, bed_top(*snap));
        stream.publish(make_part(*snap, spec, view_top));
      }
      next += period;
      const auto now = Clock::now();
      if (next < now - period) next = now;  // behind by more than a frame: no burst to catch up
      std::unique_lock lock(stream.mu);
      stream.cv.wait_until(lock, next, [&] { return stream.stop.load(); });
    }
  } catch (const std::exception&) {
    // Deleted, stopping, or the replay failed: the stream ends, cut.
  }
  stream.finish();
}

FrameSpec read_spec(const Query& q) {
  FrameSpec spec;
  spec.fps = static_cast<int>(q.integer("fps", kDefaultFps, 1, kMaxFps));
  spec.width = static_cast<int>(q.integer("width", kDefaultWidth, 16, kMaxFrameSize));
  spec.height = static_cast<int>(q.integer("height", kDefaultHeight, 16, kMaxFrameSize));
  spec.quality = static_cast<int>(q.integer("quality", kDefaultQuality, 10, 100));
  spec.bed = q.choice("crop", "box", {"box", "bed"}) == "bed";
  return spec;
}

/// The replay's range and step, settled against the stored run.
void settle_replay(FrameSpec& spec, const Query& q, const RunRecord& record, double frequency) {
  const auto cycle = [](double x) { return x >= 0.0; };
  spec.from = q.real("from", 0.0, cycle, "a cycle >= 0");
  spec.to = q.real("to", record.last_cycle, cycle, "a cycle >= 0");
  check_replay_range(record, spec.from, spec.to);
  const double pace = q.real(
      "pace", 1.0, [](double x) { return x >= Session::kMinPace && x <= Session::kMaxPace; },
      "simulated seconds per wall second from " + shortest(Session::kMinPace) + " to " +
          shortest(Session::kMaxPace));
  if (q.has("every") && q.has("pace")) {
    throw ApiError(400,
                   "every and pace both given: every sets the cycles a picture, pace the "
                   "speed; give one",
                   "every");
  }
  spec.every = q.real(
      "every", pace * frequency / spec.fps, [](double x) { return x >= 1e-4 && x <= 1e6; },
      "a number of cycles a picture from 1e-4 to 1e6");
}

}  // namespace

void install_frame_routes(const AddRoute& route, FrameRoutes context) {
  struct Shared {
    FrameRoutes context;
    std::mutex mu;
    std::map<std::string, std::weak_ptr<FrameStream>> by_session;  // the newest of each
  };
  const auto shared = std::make_shared<Shared>();
  shared->context = std::move(context);

  route("GET", "/api/sessions/([^/]+)/frames",
        [shared](const httplib::Request& req, httplib::Response& res) {
          const Query q(
              req, {"fps", "width", "height", "quality", "crop", "from", "to", "every", "pace"});
          auto session = shared->context.sessions->get(req.matches[1]);
          FrameSpec spec = read_spec(q);
          std::optional<RunRecord> record;
          if (q.has("from")) {
            record = session->run_record();  // 409 when there is nothing stored to replay
            const nlohmann::json config = session->describe()["config"];
            const double frequency = config["drive"].value("frequency", 0.0);
            if (!(frequency > 0.0) && !q.has("every")) {
              throw ApiError(400,
                             "session " + session->id() +
                                 " has no drive frequency: give every "
                                 "(cycles a picture)",
                             "every");
            }
            spec.replay = true;
            settle_replay(spec, q, *record, frequency);
          } else {
            for (const char* name : {"to", "every", "pace"}) {
              if (q.has(name)) {
                throw ApiError(400,
                               std::string(name) +
                                   " is for a replay: give from= as well (the "
                                   "live stream follows the session; its pace is POST .../pace)",
                               name);
              }
            }
            session->snapshot();  // 409 now, for models without particles
          }
          auto stream = std::make_shared<FrameStream>();
          // A client that goes stops the stream at once (the watchdog's
          // look), not at the next picture's write.
          const std::weak_ptr<FrameStream> watched = stream;
          if (!shared->context.open_stream([watched] {
                if (auto s = watched.lock()) {
                  s->stop = true;
                  s->cv.notify_all();
                }
              })) {
            res.set_header("Connection", "close");
            throw ApiError(503,
                           "too many open streams (--threads - 2, shared with the occupation "
                           "streams); close one");
          }
          {
            std::lock_guard lock(shared->mu);
            std::weak_ptr<FrameStream>& slot = shared->by_session[session->id()];
            if (auto older = slot.lock()) {  // one stream per session: the newest
              older->stop = true;
              older->cv.notify_all();
            }
            slot = stream;
          }
          stream->producer = std::thread(produce, std::ref(*stream), session, spec,
                                         std::move(record), shared->context.stopping);
          res.set_header("Cache-Control", "no-store");
          res.set_header("X-Accel-Buffering", "no");
          res.set_header("X-Frame-Fps", std::to_string(spec.fps));
          if (spec.replay) {
            res.set_header("X-Frame-From", shortest(spec.from));
            res.set_header("X-Frame-To", shortest(spec.to));
            res.set_header("X-Frame-Every", shortest(spec.every));
          }
          res.status = 200;
          auto sent = std::make_shared<std::uint64_t>(0);
          res.set_chunked_content_provider(
              std::string("multipart/x-mixed-replace; boundary=") + kBoundary,
              [stream, sent](std::size_t, httplib::DataSink& sink) {
                std::string part;
                {
                  std::unique_lock lock(stream->mu);
                  stream->cv.wait_for(lock, std::chrono::seconds(1), [&] {
                    return stream->made > *sent || stream->finished || stream->stop.load();
                  });
                  if (stream->made > *sent) {
                    part = stream->part;
                    *sent = stream->made;
                  } else if (stream->finished || stream->stop.load()) {
                    lock.unlock();
                    sink.done();
                    return true;
                  }
                }
                if (part.empty()) return true;  // nothing new within a second; look again
                return sink.write(part.data(), part.size());
              },
              [shared, stream, id = session->id()](bool) {
                stream->halt();
                {
                  std::lock_guard lock(shared->mu);
                  auto it = shared->by_session.find(id);
                  if (it != shared->by_session.end() &&
                      (it->second.expired() || it->second.lock() == stream)) {
                    shared->by_session.erase(it);
                  }
                }
                shared->context.close_stream();
              });
        });
}

}  // namespace gran
