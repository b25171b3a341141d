#include "server/sessions/session.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <time.h>

#include "server/io/errors.h"
#include "core/util/never.h"
#include "server/io/base64.h"
#include "server/io/json_reader.h"

namespace gran {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

/// At most this many cycles per chunk, so that a run without events (an
/// empty box) still returns to the worker loop.
constexpr double kMaxChunkCycles = 50.0;
constexpr const char* kStateFormat = "granserve-session";
constexpr int kStateVersion = 1;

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


SessionState parse_state(const std::string& s) {
  for (SessionState st : {SessionState::kIdle, SessionState::kRunning, SessionState::kPaused,
                          SessionState::kFinished, SessionState::kFailed}) {
    if (s == to_string(st)) return st;
  }
  throw FieldError("state.state", "got \"" + s +
                                      "\": allowed idle, running, paused, finished, failed");
}

}  // namespace

json live_change_json(const LiveChange& c) {
  return {{"seq", c.seq}, {"t", c.t}, {"cycle", c.cycle}, {"set", c.set}};
}

const char* to_string(SessionState state) {
  switch (state) {
    case SessionState::kIdle: return "idle";
    case SessionState::kRunning: return "running";
    case SessionState::kPaused: return "paused";
    case SessionState::kFinished: return "finished";
    case SessionState::kFailed: return "failed";
  }
  return "?";
}

// --- RowStore ---------------------------------------------------------------

void RowStore::clear(int width) {
  width_ = std::max(width, 1);
  size_ = 0;
  blocks_.clear();
}

void RowStore::append(const std::vector<double>& values) {
  const std::size_t w = static_cast<std::size_t>(width_);
  const std::size_t rows = values.size() / w;
  for (std::size_t r = 0; r < rows; ++r) {
    if (size_ % kBlockRows == 0) {
      blocks_.emplace_back();
      blocks_.back().reserve(kBlockRows * w);
    }
    blocks_.back().insert(blocks_.back().end(), values.begin() + r * w,
                          values.begin() + (r + 1) * w);
    ++size_;
  }
}

void RowStore::copy(std::uint64_t first, std::uint64_t last, std::vector<double>& out) const {
  last = std::min(last, size_);
  const std::size_t w = static_cast<std::size_t>(width_);
  while (first < last) {
    const std::vector<double>& block = blocks_[first / kBlockRows];
    const std::uint64_t in_block = first % kBlockRows;
    const std::uint64_t n = std::min(last - first, kBlockRows - in_block);
    out.insert(out.end(), block.begin() + in_block * w, block.begin() + (in_block + n) * w);
    first += n;
  }
}

// --- Session ----------------------------------------------------------------

Session::Session(std::string id, std::string preset, EngineSpec spec)
    : id_(std::move(id)), preset_(std::move(preset)), spec_(std::move(spec)) {}

Session::Session(std::string id, std::string preset, EngineSpec spec,
                 std::unique_ptr<SessionEngine> engine)
    : Session(std::move(id), std::move(preset), std::move(spec)) {
  start_worker(std::move(engine));
}

void Session::start_worker(std::unique_ptr<SessionEngine> engine) {
  {
    std::lock_guard lock(mu_);
    engine_ = std::move(engine);
    layout_ = engine_->layout();
    if (rows_.size() == 0) rows_.clear(layout_.width());
    refresh_cache_locked(*engine_);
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
  std::unique_lock lock(mu_);
  for (;;) {
    work_cv_.wait(lock, [&] {
      return closing_ || !tasks_.empty() || state_ == SessionState::kRunning;
    });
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
      refresh_cache_locked(*engine_);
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
    in_chunk_ = true;
    lock.unlock();

    scratch.clear();
    std::string failure;
    const auto t0 = Clock::now();
    const double cpu0 = thread_cpu_seconds();
    const std::uint64_t e0 = engine_->events();
    bool done = false;
    try {
      done = engine_->advance(target, budget, kMaxChunkCycles);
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
    } else if (state_ == SessionState::kRunning && rows_.size() >= max_samples_) {
      state_ = SessionState::kPaused;
      ++version_;
    }
    news_cv_.notify_all();
  }
}

SessionState Session::state() const {
  std::lock_guard lock(mu_);
  return state_;
}

bool Session::fresh_locked() const {
  return state_ == SessionState::kIdle && rows_.size() == 0 && events_ == 0 && t_ == 0.0;
}

namespace {

// `cycles` on the sampling grid when it is within round-off of it (a chunk
// ends a hair, 1e-9 of the clock `at`, past a sample), as at every sample.
double snap_cycle(double cycles, double every, double at) {
  const double snapped = std::round(cycles / every) * every;
  return std::fabs(cycles - snapped) <= 1e-8 * std::max(1.0, std::fabs(at)) ? snapped : cycles;
}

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
      {"sample_limit", max_samples_ == UINT64_MAX ? json() : json(max_samples_)},
      {"limit", rows_.size() >= max_samples_
                    ? json("the sample limit (--max-samples) is reached: the run paused")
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
  d["live_keys"] = live_keys_;
  json changes = json::array();
  for (const LiveChange& c : changes_) {
    changes.push_back(live_change_json(c));
  }
  d["changes"] = changes;
  return d;
}

void Session::run(std::optional<double> cycles) {
  std::lock_guard lock(mu_);
  if (closing_) throw DomainError(ErrorKind::kNotFound, "session " + id_ + " was deleted");
  if (state_ == SessionState::kRunning) {
    throw DomainError(ErrorKind::kConflict, "session " + id_ + " is already running; pause it first");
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
    state_ = SessionState::kIdle;  // the worker stops after its chunk
    base = spec_;
  }
  on_worker([this, base](SessionEngine& engine) {
    EngineSpec spec = base;
    spec.config = engine.config();
    std::unique_ptr<SessionEngine> fresh = make_engine(spec);
    std::lock_guard lock(mu_);
    engine_ = std::move(fresh);
    spec_.config = spec.config;
    layout_ = engine_->layout();
    rows_.clear(layout_.width());
    changes_.clear();
    state_ = SessionState::kIdle;
    error_.clear();
    requested_cycles_.reset();
    start_cycle_ = 0.0;
    target_cycle_ = 0.0;
    run_wall_seconds_ = 0.0;
    cpu_seconds_ = 0.0;
    events_per_second_ = 0.0;
    ++version_;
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
    base = spec_;
    // What is wrong with the patch itself (unknown key, type, range) is a
    // 400 whatever the session's state; only a valid change of a key that
    // cannot change now is a 409. (Parsing only: nothing is built.)
    EngineSpec trial = base;
    trial.config.merge_patch(patch);
    check_config(trial);
    fresh = fresh_locked();
    if (!fresh) {
      if (state_ == SessionState::kFailed) {
        throw DomainError(ErrorKind::kConflict, "session " + id_ + " failed (" + error_ + "); reset it first");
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
      spec.config.merge_patch(patch);
      std::unique_ptr<SessionEngine> rebuilt = make_engine(spec);
      std::lock_guard lock(mu_);
      engine_ = std::move(rebuilt);
      spec_.config = engine_->config();
      layout_ = engine_->layout();
      rows_.clear(layout_.width());
      return 0;
    });
  } else {
    on_worker([this, patch](SessionEngine& engine) {
      json set = engine.apply_live(patch);
      std::lock_guard lock(mu_);
      changes_.push_back({rows_.size(), engine.time(), engine.cycle(), std::move(set)});
      ++version_;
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

std::string Session::fingerprint() const {
  std::lock_guard lock(mu_);
  return std::to_string(version_) + "/" + std::to_string(events_) + "/" +
         std::to_string(rows_.size()) + "/" + std::to_string(changes_.size()) + "/" +
         std::to_string(std::hash<std::string>{}(config_cache_.dump()));
}

json Session::state_document(bool with_samples) {
  std::string saved = on_worker([](SessionEngine& engine) { return engine.save(); });
  std::lock_guard lock(mu_);
  json doc = {
      {"format", kStateFormat},
      {"version", kStateVersion},
      {"id", id_},
      {"model", to_string(spec_.model)},
      {"preset", preset_.empty() ? json() : json(preset_)},
      {"sample_every", spec_.sample_every},
      {"config", config_cache_},
      {"state", to_string(state_)},
      {"error", error_.empty() ? json() : json(error_)},
      {"run",
       {{"requested_cycles", requested_cycles_ ? json(*requested_cycles_) : json()},
        {"start_cycle", start_cycle_},
        {"target_cycle", json_number(target_cycle_)},
        {"wall_seconds", run_wall_seconds_},
        {"cpu_seconds", cpu_seconds_}}},
      {"t", t_},
      {"cycle", snap_cycle(cycle_, spec_.sample_every, cycle_)},
      {"events", events_},
      {"engine", base64_encode(saved)},
  };
  json changes = json::array();
  for (const LiveChange& c : changes_) {
    changes.push_back(live_change_json(c));
  }
  doc["changes"] = changes;
  if (with_samples) {
    std::vector<double> flat;
    rows_.copy(0, rows_.size(), flat);
    json rows = json::array();
    rows.get_ref<json::array_t&>().reserve(flat.size());
    for (double x : flat) rows.push_back(json_number(x));
    doc["series"] = {{"width", rows_.width()}, {"columns", layout_.columns()}, {"rows", rows}};
  }
  return doc;
}

std::unique_ptr<Session> Session::restore(std::string id, const json& doc) {
  try {
    ObjectReader in(doc, "state");
    in.ignore({"id", "t", "cycle", "events"});
    std::string format, model_name, state_name = "idle", engine_text;
    in.string("format", format);
    if (format != kStateFormat) {
      throw FieldError("state.format", "got \"" + format + "\": allowed \"" + kStateFormat + "\"");
    }
    int version = 0;
    in.integer("version", version, kStateVersion, kStateVersion);
    const int model = in.choice("model", {"edmd", "meanfield"});
    if (model < 0) throw FieldError("state.model", "missing: allowed \"edmd\", \"meanfield\"");
    std::string preset;
    if (const json* p = in.get("preset"); p && !p->is_null()) {
      if (!p->is_string()) throw FieldError("state.preset", "expected a string or null");
      preset = p->get<std::string>();
    }
    EngineSpec spec;
    spec.model = model == 0 ? SessionModel::kEdmd : SessionModel::kMeanField;
    in.number("sample_every", spec.sample_every);
    const json* config = in.get("config");
    if (!config || !config->is_object()) throw FieldError("state.config", "expected an object");
    spec.config = *config;
    in.string("state", state_name);
    SessionState state = parse_state(state_name);
    std::string error;
    if (const json* e = in.get("error"); e && e->is_string()) error = e->get<std::string>();
    std::optional<double> requested;
    double start_cycle = 0.0, target_cycle = 0.0, wall_seconds = 0.0, cpu_seconds = 0.0;
    if (const json* run = in.get("run")) {
      ObjectReader r(*run, "state.run");
      if (const json* q = r.get("requested_cycles"); q && !q->is_null()) {
        if (!q->is_number()) throw FieldError("state.run.requested_cycles", "expected a number");
        requested = q->get<double>();
      }
      r.number("start_cycle", start_cycle);
      if (const json* tc = r.get("target_cycle")) {
        if (tc->is_null()) {
          target_cycle = kNever;
        } else if (tc->is_number()) {
          target_cycle = tc->get<double>();
        } else {
          throw FieldError("state.run.target_cycle", "expected a number or null");
        }
      }
      // Absent in documents saved before they were kept: 0.
      r.number("wall_seconds", wall_seconds);
      r.number("cpu_seconds", cpu_seconds);
      if (!(wall_seconds >= 0.0)) throw FieldError("state.run.wall_seconds", "expected >= 0");
      if (!(cpu_seconds >= 0.0)) throw FieldError("state.run.cpu_seconds", "expected >= 0");
      r.finish();
    }
    in.string("engine", engine_text);
    std::string saved;
    try {
      saved = base64_decode(engine_text);
    } catch (const std::invalid_argument& e) {
      throw FieldError("state.engine", e.what());
    }
    std::unique_ptr<SessionEngine> engine;
    try {
      engine = load_engine(spec, saved);
    } catch (const FieldError& e) {
      throw FieldError("state.config" + (e.field().empty() ? "" : "." + e.field()), e.what());
    } catch (const std::exception& e) {
      throw FieldError("state.engine", std::string("cannot be loaded: ") + e.what());
    }
    const SeriesLayout layout = engine->layout();
    std::vector<double> flat;
    if (const json* series = in.get("series")) {
      ObjectReader s(*series, "state.series");
      int width = 0;
      s.integer("width", width, 1, 1 << 20);
      if (width != layout.width()) {
        throw FieldError("state.series.width", "got " + std::to_string(width) + ": the config's "
                                               "series has " + std::to_string(layout.width()));
      }
      s.ignore({"columns"});
      const json* rows = s.get("rows");
      if (!rows || !rows->is_array() || rows->size() % static_cast<std::size_t>(width) != 0) {
        throw FieldError("state.series.rows", "expected a flat list of numbers, width per row");
      }
      flat.reserve(rows->size());
      for (const json& x : *rows) {
        if (x.is_number()) {
          flat.push_back(x.get<double>());
        } else if (x.is_null()) {
          flat.push_back(NAN);
        } else {
          throw FieldError("state.series.rows", "expected numbers, got " + show_json(x));
        }
      }
      s.finish();
    }
    std::vector<LiveChange> changes;
    if (const json* list = in.get("changes")) {
      if (!list->is_array()) throw FieldError("state.changes", "expected a list");
      for (const json& c : *list) {
        ObjectReader cr(c, "state.changes");
        LiveChange lc;
        cr.unsigned_integer("seq", lc.seq);
        cr.number("t", lc.t);
        cr.number("cycle", lc.cycle);
        if (const json* set = cr.get("set")) lc.set = *set;
        cr.finish();
        changes.push_back(std::move(lc));
      }
    }
    in.finish();

    std::unique_ptr<Session> session(new Session(std::move(id), preset, spec));
    session->spec_.config = engine->config();
    session->rows_.clear(layout.width());
    session->rows_.append(flat);
    session->changes_ = std::move(changes);
    session->state_ = state == SessionState::kRunning ? SessionState::kPaused : state;
    session->error_ = error;
    session->requested_cycles_ = requested;
    session->start_cycle_ = start_cycle;
    session->target_cycle_ = target_cycle;
    session->run_wall_seconds_ = wall_seconds;
    session->cpu_seconds_ = cpu_seconds;
    session->start_worker(std::move(engine));
    return session;
  } catch (const FieldError& e) {
    throw DomainError(ErrorKind::kBadInput, e.what(), e.field());
  }
}

}  // namespace gran
