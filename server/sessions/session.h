// One simulation (edmd or meanfield) that advances on its own worker thread,
// never on the caller's. It runs a requested number of cycles or until
// paused; the live keys (drive.amplitude, drive.frequency, restitution.r; for
// the mean field R_MF, eta and r) change while it runs and the change is in
// the time series. Every sample is kept, so results can be read after a run.
//
// Threads: only the worker touches the engine. Callers post tasks to it
// (snapshot, observables, config changes, save) and wait for the result,
// which takes at most one chunk of work (about kChunkSeconds). The time
// series and the status are read under the session's mutex, never waiting for
// the engine: a slow reader never slows the simulation.
//
// The worker also keeps checkpoints of the run (server/sessions/checkpoints.h),
// from which a fresh engine replays it (run_record(), server/sessions/replay.h).
#pragma once

#include <chrono>
#include <condition_variable>
#include <exception>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/edmd/snapshot.h"
#include "server/io/errors.h"
#include "server/sessions/checkpoints.h"
#include "server/sessions/row_store.h"
#include "server/sessions/sample_series.h"
#include "server/sessions/session_engine.h"

namespace gran {

/// kBuilding: the worker is building the engine (a large system takes
/// seconds); then kIdle, or kFailed when the build failed.
enum class SessionState { kBuilding, kIdle, kRunning, kPaused, kFinished, kFailed };
const char* to_string(SessionState state);

/// The "format" and version of a saved session document (state_document()).
/// Version 2 added the checkpoints; version 1 documents restore as before.
inline constexpr const char* kStateFormat = "granserve-session";
inline constexpr int kStateVersion = 2;
/// What a saved document keeps of the checkpoints: thinned as the store
/// thins, to at most this many and this many bytes (before base64).
inline constexpr std::size_t kDocumentCheckpoints = 32;
/// The live changes GET /api/sessions/{id} lists (the last ones; all are in
/// the occupation answers and the state document).
inline constexpr std::size_t kChangesShown = 100;
/// The most live changes one session keeps (each holds a checkpoint for the
/// replay): a PATCH beyond is 409 until a reset.
inline constexpr std::size_t kMaxLiveChanges = 10000;
inline constexpr std::size_t kDocumentCheckpointBytes = std::size_t{16} << 20;

struct RunRecord;

/// A change of live keys while the session had run: where it lands in the
/// series (the first sample taken under it) and what it set.
struct LiveChange {
  std::uint64_t seq = 0;  ///< index of the first sample taken after the change
  double t = 0.0;
  double cycle = 0.0;
  nlohmann::json set;  ///< the live keys' new values
};

/// {"seq", "t", "cycle", "set"}: a change as every body and file shows it.
nlohmann::json live_change_json(const LiveChange& change);

/// Builds a session's engine, on the session's worker thread.
using EngineBuilder = std::function<std::unique_ptr<SessionEngine>()>;

class Session {
 public:
  /// Takes ownership of a fresh engine; starts the worker thread.
  Session(std::string id, std::string preset, EngineSpec spec,
          std::unique_ptr<SessionEngine> engine);
  /// Starts the worker thread, which first calls `build` (the session is
  /// kBuilding meanwhile, its config the spec's), so that a large system
  /// is never built on the caller's thread. A build that throws leaves the
  /// session kFailed with the reason; build_error() rethrows it.
  Session(std::string id, std::string preset, EngineSpec spec, EngineBuilder build);
  /// Rebuilds a session from state_document(); throws DomainError 400 naming
  /// the bad field. A session that was running comes back paused.
  /// `series`: the rows (flat, the layout's width each) when the document
  /// has no "series" of its own, as granserve keeps them in its data dir
  /// (SessionManager: an append-only file beside the document).
  static std::unique_ptr<Session> restore(std::string id, const nlohmann::json& doc,
                                          std::vector<double> series = {});
  /// Stops and joins the worker.
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  const std::string& id() const { return id_; }
  const std::string& preset() const { return preset_; }
  /// Waits until the session is no longer kBuilding, at most `timeout`;
  /// true when it is built (or failed to be).
  bool wait_built(std::chrono::milliseconds timeout) const;
  /// The exception the build threw (null when it did not, or has not yet).
  std::exception_ptr build_error() const;
  /// False while building, and after a failed build: no engine to save.
  bool has_engine() const;
  SessionModel model() const { return spec_.model; }
  SessionState state() const;

  /// Status: state, t, cycle, events, events per second, progress of the
  /// requested run, the number of samples, an error if it failed.
  nlohmann::json status() const;
  /// status() plus the full config, derived quantities and live changes.
  nlohmann::json describe() const;

  /// Runs `cycles` more cycles; without cycles resumes a paused run that had
  /// cycles left, else runs until paused. DomainError 409 when running or failed.
  void run(std::optional<double> cycles);
  /// DomainError 409 unless running.
  void pause();
  /// Back to t = 0 with the current config (live changes included) and the
  /// same seed; clears the series.
  void reset();
  /// Applies a partial config (preset keys). Before the first run any key may
  /// change (the engine is rebuilt); afterwards only live keys (else 409
  /// naming the key). Returns describe().
  nlohmann::json patch_config(const nlohmann::json& patch);

  // The time series.
  SeriesLayout layout() const;
  std::uint64_t sample_count() const;
  /// Copies rows [first, min(first + max, count)); returns the first index
  /// after the copy.
  std::uint64_t copy_rows(std::uint64_t first, std::uint64_t max, std::vector<double>& out,
                          SeriesLayout* layout = nullptr) const;
  /// Live changes with seq >= first_seq.
  std::vector<LiveChange> changes_since(std::uint64_t first_seq) const;
  /// Bumps whenever the state changes (run, pause, finish, failure, reset).
  std::uint64_t version() const;
  /// Waits until there are more than `known_samples` samples, the version
  /// differs from `known_version`, the session closes, or `timeout` passes.
  void wait_for_news(std::uint64_t known_samples, std::uint64_t known_version,
                     std::chrono::milliseconds timeout) const;
  bool closed() const;

  // Copies out of the engine, made on the worker thread.
  /// DomainError 409 for models without particles.
  Snapshot snapshot();
  nlohmann::json observables();
  /// The engine's energy windows (EnergyWindows; `unavailable` says why a
  /// session has none).
  EnergyWindows energy_windows();
  /// Everything to rebuild the session: config, engine state (base64), the
  /// series (unless with_samples is false), live changes, run progress, and
  /// checkpoints (thinned to kDocumentCheckpoints, kDocumentCheckpointBytes).
  /// The engine's state, the samples and the live changes in it are taken
  /// at one moment, between two chunks of the worker: a running session's
  /// document is one state, its series exactly the samples up to it.
  /// `rows`: when given, the number of samples the document's state has
  /// (whether or not it carries them).
  nlohmann::json state_document(bool with_samples = true, std::uint64_t* rows = nullptr);
  /// Watch mode: runs at `pace` simulated seconds per wall second (1 is real
  /// time, 0.1 slow motion; kMinPace to kMaxPace), in chunks of
  /// kPaceFrameSeconds of wall time; none: as fast as possible (the
  /// default). Takes effect at once, running or not; edmd only. DomainError
  /// 400 naming "pace" otherwise.
  void set_pace(std::optional<double> pace);
  static constexpr double kMinPace = 1e-3;
  static constexpr double kMaxPace = 1e3;
  static constexpr double kPaceFrameSeconds = 1.0 / 30.0;
  /// Counts resets: a series saved under another epoch is not a prefix of
  /// this one's.
  std::uint64_t series_epoch() const;

  /// A copy of what a replay of the stored run needs (server/sessions/replay.h):
  /// the checkpoints, the live changes and the cycles they cover. DomainError
  /// 409 for models without particles, and when no checkpoint is kept (the
  /// session has never run, or one state of it exceeds the checkpoint budget).
  RunRecord run_record() const;

  /// What a state_document() now would differ by from an earlier one: the
  /// version, the events, the samples, the live changes and the config.
  /// Equal fingerprints mean nothing to save again.
  std::string fingerprint() const;

  /// Stops the worker; later calls that need it throw DomainError 404.
  void close();

  /// The most samples the session keeps (--max-samples): a run that reaches
  /// it pauses there (its last chunk ends before the next sample is due),
  /// `limit` in the status says so, and run() answers 409.
  void set_sample_limit(std::uint64_t max_samples);
  /// The most disks a PATCH of the config may ask for (--max-disks).
  void set_disk_limit(long long max_disks);
  /// Counts this session's series in the server's `budget` (--max-series-mib):
  /// a run pauses when the budget is used up, and a run cannot start then.
  void set_series_budget(std::shared_ptr<SeriesBudget> budget);
  /// Spills the series' old rows to disk, in `dir` ("": the temporary dir;
  /// row_store.h), so that a long run keeps about 33 MB of it in memory.
  /// Logs to `log` and keeps the rows in memory when no file can be opened.
  void enable_spill(const std::string& dir, std::ostream& log);
  /// Worker seconds of running between two periodic checkpoints (default
  /// kCheckpointSeconds; the tests take them more often).
  void set_checkpoint_seconds(double seconds);

 private:
  Session(std::string id, std::string preset, EngineSpec spec);
  void start_worker(std::unique_ptr<SessionEngine> engine);
  /// Makes `engine` the session's: layout, an empty series of its width
  /// (unless restored rows are there), the caches.
  void install_engine_locked(std::unique_ptr<SessionEngine> engine);
  /// The 409 of a session whose build failed, for calls that need its engine.
  DomainError no_engine_locked() const;
  void worker_main();
  /// Runs `fn(engine)` on the worker thread and returns its result.
  template <class Fn>
  auto on_worker(Fn fn) -> decltype(fn(std::declval<SessionEngine&>()));
  /// The engine's save(), and what goes with it at that moment (the
  /// samples, clocks, config and live changes so far), run on the worker
  /// between two chunks (session_document.cpp).
  struct EngineSaved {
    std::string saved;
    std::uint64_t rows = 0;
    std::size_t changes = 0;
    double t = 0.0, cycle = 0.0;
    std::uint64_t events = 0;
    nlohmann::json config;
  };
  EngineSaved save_engine();
  /// On the worker thread, without mu_: keeps the engine's state as a
  /// checkpoint, unless the newest checkpoint is that state already.
  void take_checkpoint(const SessionEngine& engine);
  nlohmann::json checkpoints_json_locked() const;
  void refresh_cache_locked(const SessionEngine& engine);
  nlohmann::json status_locked() const;
  bool fresh_locked() const;

  const std::string id_;
  const std::string preset_;
  EngineSpec spec_;  // model, sample_every; config as last rebuilt

  mutable std::mutex mu_;
  mutable std::condition_variable work_cv_;  // wakes the worker
  mutable std::condition_variable news_cv_;  // wakes readers
  std::vector<std::function<void()>> tasks_;
  std::unique_ptr<SessionEngine> engine_;  // touched by the worker only once started
  std::thread worker_;
  bool closing_ = false;
  bool in_chunk_ = false;  // the worker is advancing the engine (outside mu_)
  std::exception_ptr build_error_;  // what the builder threw

  SessionState state_ = SessionState::kIdle;
  std::uint64_t series_epoch_ = 0;  // reset() counts up
  // Watch mode (set_pace): simulated seconds per wall second, 0 as fast as
  // possible; the moment from which the pace is kept.
  double pace_ = 0.0;
  struct PaceOrigin {
    std::chrono::steady_clock::time_point wall;
    double t = 0.0;
  };
  std::optional<PaceOrigin> pace_origin_;
  std::string error_;
  std::uint64_t version_ = 0;
  std::optional<double> requested_cycles_;  // of the current or last run
  double start_cycle_ = 0.0;
  double target_cycle_ = 0.0;  // +inf: until paused
  RowStore rows_;
  std::shared_ptr<SeriesBudget> series_budget_;  // the server's, or null
  bool budget_exceeded_locked() const;
  SeriesLayout layout_;
  std::vector<LiveChange> changes_;
  CheckpointStore checkpoints_;
  double checkpoint_wall_ = 0.0;  // worker seconds spent running since the last checkpoint
  double checkpoint_seconds_ = kCheckpointSeconds;
  // Cached from the engine after each chunk (read without the engine).
  double t_ = 0.0, cycle_ = 0.0;
  std::uint64_t events_ = 0;
  nlohmann::json config_cache_, derived_cache_;
  std::vector<std::string> live_keys_;
  double events_per_second_ = 0.0;
  double run_wall_seconds_ = 0.0;  // of the current or last run
  double cpu_seconds_ = 0.0;       // worker CPU time since t = 0 (or the restore)
  std::uint64_t budget_ = 20000;  // events per chunk, adapted to kChunkSeconds
  std::uint64_t max_samples_ = UINT64_MAX;
  long long max_disks_ = INT64_MAX;
};

/// Wall time one chunk of work aims at: bounds how long a caller waits.
inline constexpr double kChunkSeconds = 0.02;

}  // namespace gran
