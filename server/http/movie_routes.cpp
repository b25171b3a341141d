// GET /api/sessions/{id}/movie (docs/api.md): a stretch of a session's stored
// run, replayed by a fresh engine (server/sessions/replay.h), each frame
// drawn by the renderer (server/render/renderer.h) and encoded by libavcodec
// (server/render/movie_encoder.h).
//
// One movie at a time per server: another request while one renders gets a
// 503 with Retry-After. The work runs on a thread of its own (its OSMesa
// context goes with it when it ends), never on the session's worker, which
// goes on undisturbed; the HTTP thread waits for it. Between frames, and
// between chunks of the replay, it looks at the server's stop flag, so that
// SIGTERM never waits for a long movie.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <httplib.h>

#include "core/util/format.h"
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/routes.h"
#include "server/io/extxyz.h"
#include "server/render/caption.h"
#include "server/sessions/analysis_tasks.h"
#include "server/render/movie_encoder.h"
#include "server/render/renderer.h"
#include "server/sessions/replay.h"
#include "server/sessions/session.h"
#include "server/sessions/session_manager.h"

namespace gran {

namespace {

constexpr int kMaxMovieFrames = 3000;
constexpr int kDefaultFps = 25;
/// Without ?every=, frames are whole cycles apart (the base at the same
/// phase in each: a stroboscope), as few as keep the movie within this.
constexpr double kDefaultMovieSeconds = 20.0;
/// Without ?width= and ?height=, the longer side of the picture, and the
/// narrowest picture with a caption (narrower, its one line of text shrinks
/// below legibility: a tall box at 640 pixels is 240 wide).
constexpr int kDefaultLongSide = 640;
constexpr int kDefaultCaptionedWidth = 480;
constexpr double kMinEvery = 1e-3;
constexpr double kMaxEvery = 1e9;
constexpr int kRetryAfterSeconds = 10;
// A movie stops after this much wall time (3000 frames of 1920 x 1920 take
// about 250 s on 2 cores): an abandoned one frees the slot.
constexpr std::chrono::seconds kMovieDeadline{600};
/// A trajectory's frames times its disks, at most (~100 bytes a line: 2 GB).
constexpr double kMaxTrajectoryDiskFrames = 2e7;

/// What one request asks for, checked.
struct MovieSpec {
  MovieFormat format = MovieFormat::kMp4;
  int fps = kDefaultFps;
  int width = 0, height = 0;  // 0: from the box's aspect
  bool caption = true;
  double from = 0.0, to = 0.0, every = 1.0;
  int frames = 1;
};

struct Movie {
  std::string bytes;
  std::string codec;
  int frames = 0;
  int width = 0, height = 0;
};

/// ?width= or ?height=: even (yuv420p halves both), kMinMovieSize..kMaxMovieSize;
/// 0 when absent.
int even_size(const Query& q, const char* name, int lowest) {
  if (!q.has(name)) return 0;
  const std::string text = q.text(name, "");
  const std::int64_t v = parse_integer(name, text, lowest, kMaxMovieSize);
  if (v % 2 != 0) {
    throw ApiError(400, std::string(name) + " = \"" + text + "\": allowed an even number from " +
                            std::to_string(lowest) + " to " + std::to_string(kMaxMovieSize) +
                            " (the movie's colours are stored at half resolution)",
                   name);
  }
  return static_cast<int>(v);
}

int even(double x, int lowest) {
  const int v = 2 * static_cast<int>(std::lround(x / 2.0));
  return std::clamp(v, lowest, kMaxMovieSize);
}

/// The picture's size: what the request gave, the rest from the box's
/// aspect as the renderer fits it (the base's band below the box, the
/// caption band above it).
std::pair<int, int> movie_size(const Snapshot& s, const MovieSpec& spec) {
  const int lowest = spec.caption ? kMinCaptionedHeight : kMinMovieSize;
  if (spec.width > 0 && spec.height > 0) return {spec.width, spec.height};
  const double w = s.box_width > 0.0 ? s.box_width : 1.0;
  const double h = s.box_height > 0.0 ? s.box_height : 1.0;
  const double aspect = w / (h + std::max(0.04 * std::max(w, h), 1.5 * std::fabs(s.base_z)));
  auto band = [&](int height) { return spec.caption ? caption_band_height(height) : 0; };
  if (spec.height > 0) return {even(aspect * (spec.height - band(spec.height)), kMinMovieSize), spec.height};
  if (spec.width > 0) {
    const double scene = spec.width / aspect;
    return {spec.width, even(scene + band(static_cast<int>(scene)), lowest)};
  }
  if (aspect >= 1.0) {
    const double scene = kDefaultLongSide / aspect;
    return {kDefaultLongSide, even(scene + band(static_cast<int>(scene)), lowest)};
  }
  const int width = even(aspect * (kDefaultLongSide - band(kDefaultLongSide)), kMinMovieSize);
  return {spec.caption ? std::max(width, kDefaultCaptionedWidth) : width, kDefaultLongSide};
}

/// The query, checked (400 naming the parameter); from, to and every are
/// settled against the record by settle_range().
MovieSpec read_query(const Query& q) {
  MovieSpec spec;
  spec.format = q.choice("format", "mp4", {"mp4", "webm"}) == "webm" ? MovieFormat::kWebm
                                                                     : MovieFormat::kMp4;
  spec.fps = static_cast<int>(q.integer("fps", kDefaultFps, 1, 60));
  spec.caption = q.choice("caption", "1", {"0", "1"}) == "1";
  spec.width = even_size(q, "width", kMinMovieSize);
  spec.height = even_size(q, "height", spec.caption ? kMinCaptionedHeight : kMinMovieSize);
  const auto cycle = [](double x) { return x >= 0.0; };
  spec.from = q.real("from", NAN, cycle, "a cycle >= 0");
  spec.to = q.real("to", NAN, cycle, "a cycle >= 0");
  spec.every = q.real("every", NAN, [](double x) { return x >= kMinEvery && x <= kMaxEvery; },
                      "a number of cycles from " + shortest(kMinEvery) + " to " + shortest(kMaxEvery));
  return spec;
}

/// Fills in the defaults of from, to and every from the stored run, checks
/// the range against it (409 naming the cycles there are) and bounds the
/// number of frames (400 naming every).
void settle_range(MovieSpec& spec, const RunRecord& record) {
  if (std::isnan(spec.from)) spec.from = record.first_cycle;
  if (std::isnan(spec.to)) spec.to = record.last_cycle;
  check_replay_range(record, spec.from, spec.to);
  const double span = spec.to - spec.from;
  if (std::isnan(spec.every)) {
    const double frames = kDefaultMovieSeconds * spec.fps;
    spec.every = std::max(1.0, std::ceil(span / (frames - 1.0)));
  }
  const double steps = span / spec.every;
  if (steps + 1.0 > kMaxMovieFrames + 1e-9) {
    throw ApiError(400, "every = " + shortest(spec.every) + ": cycles " + shortest(spec.from) +
                            " to " + shortest(spec.to) + " would make " +
                            significant(std::floor(steps + 1e-9) + 1.0, 12) + " frames; allowed at most " +
                            std::to_string(kMaxMovieFrames) + " (every >= " +
                            significant(span / (kMaxMovieFrames - 1), 6) + ")",
                   "every");
  }
  spec.frames = static_cast<int>(std::floor(steps + 1e-9)) + 1;
}

/// Replays, renders and encodes; on the movie's own thread.
/// `why_stop` says why the movie must stop now (nullptr: it goes on);
/// `progress` hears the fraction of frames made.
Movie make_movie(const RunRecord& record, const MovieSpec& spec,
                 const std::function<const char*()>& why_stop,
                 const std::function<void(double)>& progress) {
  Replay replay(record, [&why_stop] { return why_stop() != nullptr; });
  std::unique_ptr<MovieEncoder> encoder;
  Movie movie;
  for (int k = 0; k < spec.frames; ++k) {
    if (const char* why = why_stop()) {
      throw DomainError(ErrorKind::kUnavailable, std::string("the movie was cancelled: ") + why);
    }
    const double cycle = std::min(spec.to, spec.from + k * spec.every);
    const Snapshot snapshot = replay.at(cycle);
    if (!encoder) {
      std::tie(movie.width, movie.height) = movie_size(snapshot, spec);
      encoder = std::make_unique<MovieEncoder>(spec.format, movie.width, movie.height, spec.fps);
    }
    const std::string caption = spec.caption ? snapshot_caption(snapshot, record.preset) : "";
    encoder->add_frame(render_snapshot_rgb(snapshot, movie.width, movie.height, caption).rgb);
    progress(static_cast<double>(k + 1) / spec.frames);
  }
  movie.frames = encoder->frames();
  movie.codec = encoder->codec();
  movie.bytes = encoder->finish();
  return movie;
}

/// "s1-cycles-100-200.mp4" (ext "mp4").
std::string file_name(const std::string& id, const MovieSpec& spec, const std::string& ext) {
  std::string safe;
  for (char c : id) safe += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return safe + "-cycles-" + significant(spec.from, 10) + "-" + significant(spec.to, 10) + "." +
         ext;
}

/// Holds the server's one movie slot for the life of a request.
class MovieSlot {
 public:
  explicit MovieSlot(std::atomic<bool>& busy) : busy_(busy) {
    bool idle = false;
    held_ = busy_.compare_exchange_strong(idle, true);
  }
  ~MovieSlot() {
    if (held_) busy_ = false;
  }
  MovieSlot(const MovieSlot&) = delete;
  MovieSlot& operator=(const MovieSlot&) = delete;
  bool held() const { return held_; }

 private:
  std::atomic<bool>& busy_;
  bool held_ = false;
};

}  // namespace

void install_movie_routes(const AddRoute& route, MovieRoutes context) {
  struct Shared {
    MovieRoutes context;
    std::atomic<bool> busy{false};
  };
  const auto shared = std::make_shared<Shared>();
  shared->context = std::move(context);

  route("GET", "/api/sessions/([^/]+)/movie", [shared](const httplib::Request& req,
                                                       httplib::Response& res) {
    const Query q(req, {"from", "to", "every", "fps", "width", "height", "caption", "format"});
    auto session = shared->context.sessions->get(req.matches[1]);
    MovieSpec spec = read_query(q);
    try {
      movie_codec(spec.format);
    } catch (const EncoderUnavailable& e) {
      throw ApiError(501, e.what());
    }
    const RunRecord record = session->run_record();
    settle_range(spec, record);

    if (req.method == "HEAD") {
      // What the movie would be, without making it.
      res.set_header("X-Movie-Frames", std::to_string(spec.frames));
      res.set_header("X-Movie-Every", shortest(spec.every));
      res.set_header("Cache-Control", "no-store");
      res.status = 200;
      res.set_content("", mime_type(spec.format));
      return;
    }
    const MovieSlot slot(shared->busy);
    if (!slot.held()) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      throw ApiError(503, "another movie is being made (one at a time per server); retry in a while");
    }
    // It stops when the server stops, when its session is deleted, when its
    // client hangs up and at its deadline, so that an abandoned movie does
    // not hold the only slot. GET /api/analyses lists it with its progress.
    std::optional<AnalysisTasks::Ticket> ticket;
    try {
      ticket.emplace(*shared->context.tasks, session->id(), "movie");
    } catch (const TaskStopped&) {
      throw ApiError(503, "the movie was cancelled: the server is stopping");
    }
    TaskControl& control = ticket->control();
    const std::function<bool()> server_stopping = shared->context.stopping;
    const auto deadline = std::chrono::steady_clock::now() + kMovieDeadline;
    const std::function<const char*()> why_stop = [&]() -> const char* {
      if (server_stopping()) return "the server is stopping";
      if (session->closed()) return "its session was deleted";
      if (control.cancelled.load(std::memory_order_relaxed)) return "its client hung up";
      if (std::chrono::steady_clock::now() > deadline)
        return "it took longer than its 600 s deadline";
      return nullptr;
    };
    const auto progress = [&control](double fraction) {
      control.progress.store(fraction, std::memory_order_relaxed);
    };
    std::packaged_task<Movie()> task([&record, &spec, &why_stop, &progress] {
      return make_movie(record, spec, why_stop, progress);
    });
    std::future<Movie> result = task.get_future();
    std::thread(std::move(task)).join();
    Movie movie;
    try {
      movie = result.get();
    } catch (const EncoderUnavailable& e) {
      throw ApiError(501, e.what());
    } catch (const CaptionUnavailable& e) {
      throw ApiError(501, e.what());
    }
    res.set_header("Content-Disposition", "attachment; filename=\"" + file_name(session->id(), spec, to_string(spec.format)) + "\"");
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Movie-Frames", std::to_string(movie.frames));
    res.set_header("X-Movie-Every", shortest(spec.every));
    res.set_header("X-Movie-Size", std::to_string(movie.width) + "x" + std::to_string(movie.height));
    res.set_header("X-Movie-Codec", movie.codec);
    res.status = 200;
    res.set_content(movie.bytes, mime_type(spec.format));  // httplib 0.11 copies
  });

  // GET .../trajectory: the frames of a stretch of the run as extended XYZ
  // (server/io/extxyz.h), replayed like a movie and streamed a frame at a
  // time on this thread (no picture: no render thread, no slot).
  route("GET", "/api/sessions/([^/]+)/trajectory", [shared](const httplib::Request& req,
                                                            httplib::Response& res) {
    const Query q(req, {"from", "to", "every", "format"});
    q.choice("format", "extxyz", {"extxyz"});
    auto session = shared->context.sessions->get(req.matches[1]);
    MovieSpec spec = read_query(q);
    spec.fps = kDefaultFps;
    const RunRecord record = session->run_record();
    settle_range(spec, record);
    const std::size_t disks = session->snapshot().disks.size();
    if (static_cast<double>(disks) * spec.frames > kMaxTrajectoryDiskFrames) {
      throw ApiError(400, "every = " + shortest(spec.every) + ": " + std::to_string(spec.frames) +
                              " frames of " + std::to_string(disks) + " disks; allowed at most " +
                              significant(kMaxTrajectoryDiskFrames, 6) +
                              " disk-frames (about 100 bytes each): a larger every or a "
                              "shorter range",
                     "every");
    }
    struct Job {
      RunRecord record;
      MovieSpec spec;
      std::unique_ptr<Replay> replay;
      int next = 0;
      std::chrono::steady_clock::time_point deadline;
    };
    auto job = std::make_shared<Job>();
    job->record = record;
    job->spec = spec;
    job->deadline = std::chrono::steady_clock::now() + kMovieDeadline;
    const std::function<bool()> server_stopping = shared->context.stopping;
    const auto stop = [job, session, server_stopping] {
      return server_stopping() || session->closed() ||
             std::chrono::steady_clock::now() > job->deadline;
    };
    job->replay = std::make_unique<Replay>(record, stop);
    res.set_header("Content-Disposition",
                   "attachment; filename=\"" + file_name(session->id(), spec, "extxyz") + "\"");
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Trajectory-Frames", std::to_string(spec.frames));
    res.set_header("X-Trajectory-Every", shortest(spec.every));
    res.status = 200;
    res.set_chunked_content_provider(
        "chemical/x-extxyz", [job](std::size_t, httplib::DataSink& sink) {
          std::string out;
          // A few frames a call: a few MB at most (the bound above).
          while (job->next < job->spec.frames && out.size() < (std::size_t(1) << 20)) {
            const double cycle =
                std::min(job->spec.to, job->spec.from + job->next * job->spec.every);
            try {
              append_extxyz_frame(out, job->replay->at(cycle));
            } catch (const std::exception&) {
              return false;  // stopped (deleted, stopping, deadline): the stream ends cut
            }
            ++job->next;
          }
          if (!out.empty() && !sink.write(out.data(), out.size())) return false;  // client gone
          if (job->next >= job->spec.frames) sink.done();
          return true;
        });
  });
}

}  // namespace gran
