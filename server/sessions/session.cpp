#include "server/sessions/session.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <time.h>

#include "core/util/format.h"
#include "core/util/never.h"
#include "server/io/base64.h"
#include "server/io/errors.h"
#include "server/io/json_reader.h"
#include "server/sessions/disk_limit.h"
#include "server/sessions/replay.h"

namespace gran {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

/// At most this many cycles per chunk, so that a run without events (an
/// empty box) still returns to the worker loop.
constexpr double kMaxChunkCycles = 50.0;

/// CPU time of the calling thread: what the worker spent simulating.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool reached(double cycle, double target) {
  return cycle >= target - 1e-9 * std::max(1.0, std::fabs(target));
}

/// The dotted paths of the leaves of a partial config (lists are leaves).
void leaf_paths(const json& doc, const std::string& prefix, std::vector<std::string>& out) {
  if (doc.is_object() && !doc.empty()) {
    for (auto it = doc.begin(); it != doc.end(); ++it) {
      leaf_paths(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
  } else {
    out.push_back(prefix);
  }
}


}  // namespace

json live_change_json(const LiveChange& c) {
  return {{"seq", c.seq}, {"t", c.t}, {"cycle", c.cycle}, {"set", c.set}};
}

const char* to_string(SessionState state) {
  switch (state) {
    case SessionState::kBuilding: return "building";
    case SessionState::kIdle: return "idle";
    case SessionState::kRunning: return "running";
    case SessionState::kPaused: return "paused";
    case SessionState::kFinished: return "finished";
    case SessionState::kFailed: return "failed";
  }
  return "?";
}

// --- RowStore ---------------------------------------------------------------

Session::Session(std::string id, std::string preset, EngineSpec spec)
    : id_(std::move(id)), preset_(std::move(preset)), spec_(std::move(spec)) {}

Session::Session(std::string id, std::string preset, EngineSpec spec,
                 std::unique_ptr<SessionEngine> engine)
    : Session(std::move(id), std::move(preset), std::move(spec)) {
  start_worker(std::move(engine));
}

Session::Session(std::string id, std::string preset, EngineSpec spec, EngineBuilder build)
    : Session(std::move(id), std::move(preset), std::move(spec)) {
  {
    std::lock_guard lock(mu_);
    state_ = SessionState::kBuilding;
    config_cache_ = spec_.config;  // as given, until the engine fills in the defaults
  }
  worker_ = std::thread([this, build = std::move(build)] {
    std::unique_ptr<SessionEngine> built;
    std::exception_ptr failure;
    std::string why;
    try {
      built = build();
    } catch (const std::exception& e) {
      failure = std::current_exception();
      why = e.what();
    } catch (...) {
      failure = std::current_exception();
      why = "unknown error";
    }
    {
      std::lock_guard lock(mu_);
      if (built) {
        spec_.config = built->config();
        install_engine_locked(std::move(built));
        state_ = SessionState::kIdle;
      } else {
        build_error_ = failure;
        error_ = "building the engine failed: " + why;
        state_ = SessionState::kFailed;
      }
      ++version_;
    }
    news_cv_.notify_all();
    worker_main();
  });
}

bool Session::wait_built(std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mu_);
  return news_cv_.wait_for(lock, timeout, [&] { return state_ != SessionState::kBuilding; });
}

std::exception_ptr Session::build_error() const {
  std::lock_guard lock(mu_);
  return build_error_;
}

bool Session::has_engine() const {
  std::lock_guard lock(mu_);
  return engine_ != nullptr;
}

void Session::install_engine_locked(std::unique_ptr<SessionEngine> engine) {
  engine_ = std::move(engine);
  layout_ = engine_->layout();
  if (rows_.size() == 0) rows_.clear(layout_.width());
  refresh_cache_locked(*engine_);
}

DomainError Session::no_engine_locked() const {
  return DomainError(ErrorKind::kConflict, "session " + id_ + " has no engine (" + error_ +
                                               "); delete it and create it again");
}

void Session::start_worker(std::unique_ptr<SessionEngine> engine) {
  {
    std::lock_guard lock(mu_);
    install_engine_locked(std::move(engine));
  }
  worker_ = std::thread([this] { worker_main(); });
}

Session::~Session() { close(); }

void Session::close() {
  {
    std::lock_guard lock(mu_);
    closing_ = true;
  }
  work_cv_.notify_all();
  news_cv_.notify_all();
  if (worker_.joinable() && worker_.get_id() != std::this_thread::get_id()) worker_.join();
}

bool Session::closed() const {
  std::lock_guard lock(mu_);
  return closing_;
}

void Session::refresh_cache_locked(const SessionEngine& engine) {
  t_ = engine.time();
  cycle_ = engine.cycle();
  events_ = engine.events();
  config_cache_ = engine.config();
  derived_cache_ = engine.derived();
  live_keys_ = engine.live_keys();
}

template <class Fn>
auto Session::on_worker(Fn fn) -> decltype(fn(std::declval<SessionEngine&>())) {
  using R = decltype(fn(std::declval<SessionEngine&>()));
  // The caches are refreshed before the caller gets the result, so that what
  // it reads next (describe(), status()) already shows the task's effect.
  auto task = std::make_shared<std::packaged_task<R()>>([this, fn] {
    if (!engine_) {  // the build failed: there is nothing to work on
      std::lock_guard lock(mu_);
      throw no_engine_locked();
    }
    struct Refresh {
      Session* s;
      ~Refresh() {
        std::lock_guard lock(s->mu_);
        s->refresh_cache_locked(*s->engine_);
      }
    } refresh{this};
    return fn(*engine_);
  });
  std::future<R> result = task->get_future();
  {
    std::lock_guard lock(mu_);
    if (closing_) throw DomainError(ErrorKind::kNotFound, "session " + id_ + " was deleted");
    // The queue holds the only reference: if the worker quits without
    // running it, destroying it breaks the promise and get() below throws.
    tasks_.push_back([task = std::move(task)] { (*task)(); });
  }
  work_cv_.notify_all();
  try {
    return result.get();
  } catch (const std::future_error&) {
    throw DomainError(ErrorKind::kNotFound, "session " + id_ + " was deleted");
  }
}

void Session::worker_main() {
  std::vector<double> scratch;
  bool target_pending = false;
  bool was_running = false;  // the last chunk was of the run still going on
  std::unique_lock lock(mu_);
  for (;;) {
    work_cv_.wait(lock, [&] {
      return closing_ || !tasks_.empty() || state_ == SessionState::kRunning;
    });
    if (state_ != SessionState::kRunning) {
      was_running = false;
      pace_origin_.reset();  // a resumed run keeps its pace from where it resumes
    }
    if (closing_) {
      // Calls still queued get their answer now: destroying a task that
      // never ran breaks its promise, and on_worker turns that into a 404.
      // (Left queued, they would wait for ever, holding the session alive.)
      tasks_.clear();
      break;
    }
    if (!tasks_.empty()) {
      std::vector<std::function<void()>> tasks;
      tasks.swap(tasks_);
      lock.unlock();
      for (auto& task : tasks) task();
      lock.lock();
      if (engine_) refresh_cache_locked(*engine_);
      news_cv_.notify_all();
      continue;
    }
    // A run that has just been requested fixes its target from the engine's
    // own clock (the cache may be one chunk behind).
    if (start_cycle_ < 0.0) target_pending = true;
    if (target_pending) {
      // A run that goes on from where the last one ended counts from that
      // target, not from the hair past it where the engine stopped.
      const double now = engine_->cycle();
      const bool at_last_target = std::isfinite(target_cycle_) && target_cycle_ > 0.0 &&
                                  std::fabs(now - target_cycle_) <=
                                      1e-8 * std::max(1.0, std::fabs(target_cycle_));
      start_cycle_ = at_last_target ? target_cycle_ : now;
      target_cycle_ = requested_cycles_ ? start_cycle_ + *requested_cycles_ : kNever;
      target_pending = false;
    }
    const double target = target_cycle_;
    const std::uint64_t budget = budget_;
    // The chunk ends before the sample past --max-samples is due: samples
    // fall on multiples of sample_every, so (room - 1/2) of them in cycles
    // take at most `room` (the run pauses exactly at the bound).
    double max_cycles = kMaxChunkCycles;
    // A paced run (set_pace): chunks of kPaceFrameSeconds of wall time at
    // the pace, so that the samples and the picture advance smoothly.
    if (pace_ > 0.0) {
      const double nu = config_cache_.contains("drive") && config_cache_["drive"].contains("frequency")
                            ? config_cache_["drive"]["frequency"].get<double>()
                            : 0.0;
      if (nu > 0.0) max_cycles = std::min(max_cycles, pace_ * kPaceFrameSeconds * nu);
      if (!pace_origin_) pace_origin_ = PaceOrigin{Clock::now(), t_};  // kept from here
    }
    if (max_samples_ != UINT64_MAX && rows_.size() < max_samples_) {
      const double room = static_cast<double>(max_samples_ - rows_.size());
      max_cycles = std::min(max_cycles, (room - 0.5) * engine_->sample_every());
    }
    // A checkpoint where a run starts (or resumes), and every
    // kCheckpointSeconds of running (checkpoints.h).
    const bool checkpoint_due = !was_running || checkpoint_wall_ >= checkpoint_seconds_;
    was_running = true;
    in_chunk_ = true;
    lock.unlock();
    if (checkpoint_due) take_checkpoint(*engine_);

    scratch.clear();
    std::string failure;
    const auto t0 = Clock::now();
    const double cpu0 = thread_cpu_seconds();
    const std::uint64_t e0 = engine_->events();
    bool done = false;
    try {
      done = engine_->advance(target, budget, max_cycles);
    } catch (const std::exception& e) {
      failure = e.what();
    }
    try {
      engine_->take_rows(scratch);
    } catch (const std::exception& e) {
      if (failure.empty()) failure = e.what();
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const double cpu = thread_cpu_seconds() - cpu0;
    const std::uint64_t done_events = engine_->events() - e0;

    lock.lock();
    in_chunk_ = false;
    rows_.append(scratch);
    t_ = engine_->time();
    cycle_ = engine_->cycle();
    events_ = engine_->events();
    run_wall_seconds_ += wall;
    checkpoint_wall_ += wall;
    cpu_seconds_ += cpu;
    if (wall > 1e-6 && done_events > 0) {
      const double rate = static_cast<double>(done_events) / wall;
      const double w = std::min(1.0, wall / 0.5);  // about half a second of memory
      events_per_second_ = events_per_second_ > 0.0 ? (1 - w) * events_per_second_ + w * rate
                                                    : rate;
      const double want = std::clamp(rate * kChunkSeconds, 1000.0, 5.0e7);
      budget_ = static_cast<std::uint64_t>(0.5 * static_cast<double>(budget_) + 0.5 * want);
    }
    if (!failure.empty()) {
      state_ = SessionState::kFailed;
      error_ = failure;
      ++version_;
    } else if (state_ == SessionState::kRunning && done) {
      // The engine's verdict, not reached(): a chunk cut by the event budget
      // a hair short of the target has not yet taken the sample due there.
      state_ = SessionState::kFinished;
      ++version_;
    } else if (state_ == SessionState::kRunning &&
               (rows_.size() >= max_samples_ || budget_exceeded_locked())) {
      state_ = SessionState::kPaused;
      ++version_;
    }
    news_cv_.notify_all();
    // Paced: wait until the wall clock has caught up with the simulated one
    // (from where the pace was set), waking for tasks, a pause or a close.
    if (pace_ > 0.0 && state_ == SessionState::kRunning && pace_origin_) {
      const auto due = pace_origin_->wall + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(
                                                    (t_ - pace_origin_->t) / pace_));
      work_cv_.wait_until(lock, due, [&] {
        return closing_ || !tasks_.empty() || state_ != SessionState::kRunning || !pace_origin_;
      });
    }
  }
}

void Session::set_pace(std::optional<double> pace) {
  std::lock_guard lock(mu_);
  if (pace && !(*pace >= kMinPace && *pace <= kMaxPace)) {
    throw DomainError(ErrorKind::kBadInput,
                      "pace = " + shortest(*pace) + ": allowed simulated seconds per wall second from " +
                          shortest(kMinPace) + " to " + shortest(kMaxPace) +
                          ", or null (as fast as possible)",
                      "pace");
  }
  if (pace && spec_.model != SessionModel::kEdmd) {
    throw DomainError(ErrorKind::kBadInput,
                      "pace: only an edmd session has a real time to keep (a mean-field one's is "
                      "in tau_s)",
                      "pace");
  }
  pace_ = pace.value_or(0.0);
  pace_origin_.reset();  // the new pace counts from now
  work_cv_.notify_all();
}

SessionState Session::state() const {
  std::lock_guard lock(mu_);
  return state_;
}

bool Session::fresh_locked() const {
  return state_ == SessionState::kIdle && rows_.size() == 0 && events_ == 0 && t_ == 0.0;
}

namespace {


}  // namespace

json Session::status_locked() const {
  json progress = {{"requested_cycles", requested_cycles_ ? json(*requested_cycles_) : json()}};
  const bool started = start_cycle_ >= 0.0 && state_ != SessionState::kIdle;
  // A chunk ends a hair (1e-9 relative) past its target so that the sample
  // due there is taken; that hair is round-off, not progress (2.99e-06 at
  // the start of a run reads 0).
  const double done =
      started ? std::max(0.0, snap_cycle(cycle_ - start_cycle_, spec_.sample_every, cycle_)) : 0.0;
  progress["done_cycles"] = done;
  progress["target_cycle"] = started ? json_number(target_cycle_) : json();
  progress["fraction"] = requested_cycles_ && *requested_cycles_ > 0.0
                             ? json(std::min(1.0, done / *requested_cycles_))
                             : json();
  progress["wall_seconds"] = run_wall_seconds_;
  progress["cpu_seconds"] = cpu_seconds_;
  return {
      {"id", id_},
      {"model", to_string(spec_.model)},
      {"preset", preset_.empty() ? json() : json(preset_)},
      {"state", to_string(state_)},
      {"t", t_},
      {"cycle", snap_cycle(cycle_, spec_.sample_every, cycle_)},
      {"events", events_},
      {"events_per_second", state_ == SessionState::kRunning ? events_per_second_ : 0.0},
      {"samples", rows_.size()},
      {"pace", pace_ > 0.0 ? json(pace_) : json()},
      {"sample_limit", max_samples_ == UINT64_MAX ? json() : json(max_samples_)},
      {"limit", rows_.size() >= max_samples_
                    ? json("the sample limit (--max-samples) is reached: the run paused")
                    : budget_exceeded_locked()
                    ? json("the server's series memory (--max-series-mib) is used up: runs pause; "
                           "delete or reset sessions to free it")
                    : json()},
      {"progress", progress},
      {"error", error_.empty() ? json() : json(error_)},
  };
}

json Session::status() const {
  std::lock_guard lock(mu_);
  return status_locked();
}

json Session::describe() const {
  std::lock_guard lock(mu_);
  json d = status_locked();
  d["config"] = config_cache_;
  d["derived"] = derived_cache_;
  d["sample_every"] = spec_.sample_every;
  d["averages"] = spec_.model == SessionModel::kEdmd ? json(spec_.looks ? "looks" : "exact") : json();
  d["live_keys"] = live_keys_;
  // The last kChangesShown changes (a status answer carried all of them:
  // 861 KB after 5,600); every one is in the occupation answers' "changes"
  // and in the state document.
  json changes = json::array();
  const std::size_t first = changes_.size() > kChangesShown ? changes_.size() - kChangesShown : 0;
  for (std::size_t k = first; k < changes_.size(); ++k)
    changes.push_back(live_change_json(changes_[k]));
  d["changes"] = changes;
  d["changes_total"] = changes_.size();
  d["checkpoints"] = checkpoints_json_locked();
  return d;
}

json Session::checkpoints_json_locked() const {
  if (spec_.model != SessionModel::kEdmd) return nullptr;
  const auto& list = checkpoints_.list();
  return {{"count", list.size()},
          {"bytes", checkpoints_.bytes()},
          {"first_cycle", list.empty() ? json() : json(snap_cycle(list.front()->cycle,
                                                                  spec_.sample_every,
                                                                  list.front()->cycle))}};
}

void Session::run(std::optional<double> cycles) {
  std::lock_guard lock(mu_);
  if (closing_) throw DomainError(ErrorKind::kNotFound, "session " + id_ + " was deleted");
  if (state_ == SessionState::kRunning) {
    throw DomainError(ErrorKind::kConflict, "session " + id_ + " is already running; pause it first");
  }
  if (state_ == SessionState::kBuilding) {
    throw DomainError(ErrorKind::kConflict, "session " + id_ +
                                                " is still being built; run it once its state is idle");
  }
  if (state_ == SessionState::kFailed) {
    throw DomainError(ErrorKind::kConflict, "session " + id_ + " failed (" + error_ + "); reset it first");
  }
  if (rows_.size() >= max_samples_) {
    throw DomainError(ErrorKind::kConflict, "session " + id_ + " holds " + std::to_string(rows_.size()) +
                            " samples, its limit (--max-samples " +
                            std::to_string(max_samples_) +
                            "); download its series and reset it, or sample less often "
                            "(sample_every) in a new session");
  }
  if (budget_exceeded_locked()) {
    throw DomainError(ErrorKind::kConflict,
                      "the server's series memory is used up (--max-series-mib " +
                          std::to_string(series_budget_->max() >> 20) + "): delete or reset sessions "
                          "(download their series first) before running one");
  }
  if (cycles) {
    requested_cycles_ = *cycles;
    start_cycle_ = -1.0;  // the worker fixes the target
  } else if (state_ == SessionState::kPaused &&
             (start_cycle_ < 0.0 ||
              (std::isfinite(target_cycle_) && !reached(cycle_, target_cycle_)))) {
    // resume: the target (or the request not yet started) stays
  } else {
    requested_cycles_.reset();
    start_cycle_ = -1.0;
  }
  state_ = SessionState::kRunning;
  run_wall_seconds_ = start_cycle_ < 0.0 ? 0.0 : run_wall_seconds_;
  ++version_;
  work_cv_.notify_all();
  news_cv_.notify_all();
}

void Session::pause() {
  std::unique_lock lock(mu_);
  if (state_ != SessionState::kRunning) {
    throw DomainError(ErrorKind::kConflict, std::string("session ") + id_ + " is " + to_string(state_) +
                            ", not running: nothing to pause");
  }
  state_ = SessionState::kPaused;
  ++version_;
  news_cv_.notify_all();
  // Answer once the chunk in progress (~kChunkSeconds) has been stored, so
  // that the status the caller gets, and the series it reads next, are where
  // the session stopped. Bounded: a chunk ends by its event budget.
  news_cv_.wait_for(lock, std::chrono::seconds(10), [&] { return !in_chunk_ || closing_; });
}

void Session::reset() {
  EngineSpec base;
  {
    std::lock_guard lock(mu_);
    if (closing_) throw DomainError(ErrorKind::kNotFound, "session " + id_ + " was deleted");
    if (state_ == SessionState::kBuilding) {
      throw DomainError(ErrorKind::kConflict,
                        "session " + id_ + " is still being built; it is already at t = 0");
    }
    if (!engine_) throw no_engine_locked();
    state_ = SessionState::kIdle;  // the worker stops after its chunk
    base = spec_;
  }
  on_worker([this, base](SessionEngine& engine) {
    EngineSpec spec = base;
    spec.config = engine.config();
    std::unique_ptr<SessionEngine> fresh = make_engine(spec);
    {
      std::lock_guard lock(mu_);
      engine_ = std::move(fresh);
      spec_.config = spec.config;
      layout_ = engine_->layout();
      rows_.clear(layout_.width());
      ++series_epoch_;
      changes_.clear();
      checkpoints_.clear();
      state_ = SessionState::kIdle;
      error_.clear();
      requested_cycles_.reset();
      start_cycle_ = 0.0;
      target_cycle_ = 0.0;
      run_wall_seconds_ = 0.0;
      cpu_seconds_ = 0.0;
      events_per_second_ = 0.0;
      ++version_;
    }
    take_checkpoint(*engine_);
    return 0;
  });
}

json Session::patch_config(const json& patch) {
  if (!patch.is_object()) throw DomainError(ErrorKind::kBadInput, "config patch must be a JSON object");
  std::vector<std::string> leaves;
  leaf_paths(patch, "", leaves);
  for (const std::string& leaf : leaves) {
    if (leaf == "model" || leaf.rfind("model.", 0) == 0) {
      throw DomainError(ErrorKind::kBadInput, "model: a session's model cannot change; create a new session", "model");
    }
  }
  // An empty patch changes nothing, before or after the first run.
  if (leaves.empty() || (leaves.size() == 1 && leaves[0].empty())) return describe();
  bool fresh = false;
  EngineSpec base;
  {
    std::lock_guard lock(mu_);
    if (closing_) throw DomainError(ErrorKind::kNotFound, "session " + id_ + " was deleted");
    if (state_ == SessionState::kBuilding) {
      throw DomainError(ErrorKind::kConflict, "session " + id_ +
                                                  " is still being built; change its config once "
                                                  "its state is idle");
    }
    base = spec_;
    // What is wrong with the patch itself (unknown key, type, range) is a
    // 400 whatever the session's state; only a valid change of a key that
    // cannot change now is a 409. (Parsing only: nothing is built.)
    EngineSpec trial = base;
    trial.config.merge_patch(patch);
    if (trial.model == SessionModel::kEdmd) check_disk_count(trial.config, max_disks_, "config");
    check_config(trial);
    fresh = fresh_locked();
    if (!fresh) {
      if (state_ == SessionState::kFailed) {
        throw DomainError(ErrorKind::kConflict, "session " + id_ + " failed (" + error_ + "); reset it first");
      }
      if (changes_.size() >= kMaxLiveChanges) {
        throw DomainError(ErrorKind::kConflict,
                          "session " + id_ + " holds " + std::to_string(changes_.size()) +
                              " live changes, the most a session keeps; reset it "
                              "or create a new session");
      }
      const std::set<std::string> live(live_keys_.begin(), live_keys_.end());
      for (const std::string& leaf : leaves) {
        if (!live.count(leaf)) {
          std::string allowed;
          for (const std::string& k : live_keys_) allowed += (allowed.empty() ? "" : ", ") + k;
          throw DomainError(ErrorKind::kConflict, leaf + " can only change before the first run (reset the session "
                                "first); while it runs the live keys are " + allowed,
                         leaf);
        }
      }
    }
  }
  if (fresh) {
    on_worker([this, base, patch](SessionEngine& engine) {
      EngineSpec spec = base;
      spec.config = engine.config();
      if (json after = spec.config; (after.merge_patch(patch), after == spec.config))
        return 0;  // no-op
      spec.config.merge_patch(patch);
      std::unique_ptr<SessionEngine> rebuilt = make_engine(spec);
      std::lock_guard lock(mu_);
      engine_ = std::move(rebuilt);
      spec_.config = engine_->config();
      layout_ = engine_->layout();
      rows_.clear(layout_.width());
      checkpoints_.clear();  // of the engine replaced; the first run takes one
      return 0;
    });
  } else {
    on_worker([this, patch](SessionEngine& engine) {
      // A value set to what it is changes nothing: no change recorded, no
      // checkpoint (a client re-sending its sliders grew the log without end).
      const json now = engine.config();
      if (json after = now; (after.merge_patch(patch), after == now)) return 0;
      json set = engine.apply_live(patch);
      {
        std::lock_guard lock(mu_);
        changes_.push_back({rows_.size(), engine.time(), engine.cycle(), std::move(set)});
        ++version_;
      }
      // A replay that passes this cycle reloads from here (replay.h).
      take_checkpoint(engine);
      return 0;
    });
  }
  return describe();
}

SeriesLayout Session::layout() const {
  std::lock_guard lock(mu_);
  return layout_;
}

std::uint64_t Session::sample_count() const {
  std::lock_guard lock(mu_);
  return rows_.size();
}

std::uint64_t Session::copy_rows(std::uint64_t first, std::uint64_t max, std::vector<double>& out,
                                 SeriesLayout* layout) const {
  std::lock_guard lock(mu_);
  if (layout) *layout = layout_;
  const std::uint64_t last = first + std::min(max, rows_.size() > first ? rows_.size() - first : 0);
  rows_.copy(first, last, out);
  return std::max(first, last);
}

std::vector<LiveChange> Session::changes_since(std::uint64_t first_seq) const {
  std::lock_guard lock(mu_);
  std::vector<LiveChange> out;
  for (const LiveChange& c : changes_) {
    if (c.seq >= first_seq) out.push_back(c);
  }
  return out;
}

std::uint64_t Session::version() const {
  std::lock_guard lock(mu_);
  return version_;
}

void Session::wait_for_news(std::uint64_t known_samples, std::uint64_t known_version,
                            std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mu_);
  news_cv_.wait_for(lock, timeout, [&] {
    return closing_ || rows_.size() > known_samples || version_ != known_version;
  });
}

Snapshot Session::snapshot() {
  return on_worker([this](SessionEngine& engine) {
    if (!engine.has_snapshot()) {
      throw DomainError(ErrorKind::kConflict, std::string("session ") + id_ + " is a " + to_string(engine.model()) +
                              " session: it has no particles to draw");
    }
    return engine.snapshot();
  });
}

json Session::observables() {
  return on_worker([](SessionEngine& engine) { return engine.observables(); });
}

EnergyWindows Session::energy_windows() {
  return on_worker([](SessionEngine& engine) { return engine.energy_windows(); });
}

void Session::set_sample_limit(std::uint64_t max_samples) {
  std::lock_guard lock(mu_);
  max_samples_ = max_samples;
}

void Session::set_disk_limit(long long max_disks) {
  std::lock_guard lock(mu_);
  max_disks_ = max_disks;
}

void Session::enable_spill(const std::string& dir, std::ostream& log) {
  std::lock_guard lock(mu_);
  const std::string why = rows_.enable_spill(dir);
  if (!why.empty()) log << "granserve: session " << id_ << ": " << why << "; its series stays in memory\n";
}

void Session::set_series_budget(std::shared_ptr<SeriesBudget> budget) {
  std::lock_guard lock(mu_);
  series_budget_ = budget;
  rows_.set_budget(std::move(budget));
}

void Session::set_checkpoint_seconds(double seconds) {
  std::lock_guard lock(mu_);
  checkpoint_seconds_ = seconds;
}

bool Session::budget_exceeded_locked() const {
  return series_budget_ && series_budget_->exceeded();
}

Session::EngineSaved Session::save_engine() {
  return on_worker([this](SessionEngine& engine) {
    EngineSaved out;
    out.saved = engine.save();
    out.t = engine.time();
    out.cycle = engine.cycle();
    out.events = engine.events();
    out.config = engine.config();
    // Between two chunks every sample the engine took is in rows_ already.
    std::lock_guard lock(mu_);
    out.rows = rows_.size();
    out.changes = changes_.size();
    return out;
  });
}

std::uint64_t Session::series_epoch() const {
  std::lock_guard lock(mu_);
  return series_epoch_;
}

void Session::take_checkpoint(const SessionEngine& engine) {
  if (!engine.has_snapshot()) return;  // nothing to replay
  auto checkpoint = std::make_shared<Checkpoint>();
  {
    std::lock_guard lock(mu_);
    checkpoint_wall_ = 0.0;
    const Checkpoint* newest = checkpoints_.newest();
    if (newest && newest->events == engine.events() && newest->changes == changes_.size()) return;
    // A state too large for the budget stays so: its number of disks is fixed.
    if (checkpoints_.too_large() > 0) return;
    checkpoint->changes = changes_.size();
    checkpoint->spec = spec_;
  }
  checkpoint->cycle = engine.cycle();
  checkpoint->t = engine.time();
  checkpoint->events = engine.events();
  checkpoint->spec.config = engine.config();
  checkpoint->saved = engine.save();
  std::lock_guard lock(mu_);
  checkpoints_.add(std::move(checkpoint));
}

RunRecord Session::run_record() const {
  std::lock_guard lock(mu_);
  if (spec_.model != SessionModel::kEdmd) {
    throw DomainError(ErrorKind::kConflict, "session " + id_ + " is a " + to_string(spec_.model) +
                                                " session: it has no particles to draw");
  }
  const auto& list = checkpoints_.list();
  if (list.empty()) {
    if (checkpoints_.too_large() > 0) {
      throw DomainError(ErrorKind::kConflict,
                        "session " + id_ + " cannot be replayed: one saved state of it takes " +
                            std::to_string(checkpoints_.too_large() >> 20) +
                            " MiB, more than the replay budget of " +
                            std::to_string(checkpoints_.max_bytes() >> 20) + " MiB per session");
    }
    throw DomainError(ErrorKind::kConflict,
                      "session " + id_ + " has no stored run to replay yet: run it first");
  }
  RunRecord record;
  record.session_id = id_;
  record.preset = preset_;
  record.checkpoints = list;
  record.changes = changes_;
  record.first_cycle = snap_cycle(list.front()->cycle, spec_.sample_every, list.front()->cycle);
  record.last_cycle = std::max(record.first_cycle, snap_cycle(cycle_, spec_.sample_every, cycle_));
  return record;
}

}  // namespace gran
