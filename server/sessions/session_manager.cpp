#include "server/io/presets.h"
#include "server/sessions/session_manager.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ostream>
#include <sstream>
#include <string_view>
#include <vector>

#include "core/edmd/simulation.h"
#include "server/io/atomic_file.h"
#include "server/io/errors.h"
#include "server/io/json_reader.h"
#include "server/sessions/disk_limit.h"

namespace gran {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The rows a document's "series_file" counts, read from `path`; `rows` is
/// set to their number. Throws std::runtime_error when the file holds fewer
/// or the entry is malformed.
std::vector<double> read_series_file(const json& entry, const fs::path& path,
                                     std::uint64_t& rows) {
  if (!entry.is_object() || !entry.contains("rows") || !entry.contains("width") ||
      !entry["rows"].is_number_unsigned() || !entry["width"].is_number_unsigned()) {
    throw std::runtime_error("series_file: expected {\"file\", \"rows\", \"width\"}");
  }
  rows = entry["rows"].get<std::uint64_t>();
  const std::uint64_t width = entry["width"].get<std::uint64_t>();
  if (width == 0 || width > (1u << 20) || rows > (std::uint64_t(1) << 40) / width) {
    throw std::runtime_error("series_file: " + std::to_string(rows) + " rows of " +
                             std::to_string(width) + " numbers is beyond any series");
  }
  std::error_code ec;
  const std::uint64_t have = fs::exists(path, ec) ? fs::file_size(path, ec) : 0;
  const std::uint64_t need = rows * width * sizeof(double);
  if (ec || have < need) {
    throw std::runtime_error(path.string() + " holds " + std::to_string(have) +
                             " bytes; the document counts " + std::to_string(rows) +
                             " rows of " + std::to_string(width) + " (" + std::to_string(need) +
                             " bytes)");
  }
  std::vector<double> out(rows * width);
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(need));
  if (!in) throw std::runtime_error("cannot read " + path.string());
  return out;
}
// In the data dir beside sessions/: the number of the next session id.
constexpr const char* kNextIdFile = "next-session-number";
}  // namespace

std::uint64_t session_number(const std::string& id) {
  // One spelling per number: no leading zero (s01 would alias s1).
  if (id.size() < 2 || id.size() > 19 || id[0] != 's' || id[1] == '0') return 0;
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < id.size(); ++i) {
    if (id[i] < '0' || id[i] > '9') return 0;
    n = n * 10 + static_cast<std::uint64_t>(id[i] - '0');
  }
  return n;
}

SessionManager::SessionManager(const PresetStore& presets, int max_sessions,
                               std::string data_dir)
    : presets_(presets), max_sessions_(max_sessions), data_dir_(std::move(data_dir)) {
  if (!data_dir_.empty()) {
    std::error_code ec;
    fs::create_directories(fs::path(data_dir_) / "sessions", ec);
    if (ec) {
      throw std::runtime_error("--data-dir " + data_dir_ + ": cannot create " +
                               (fs::path(data_dir_) / "sessions").string() + ": " + ec.message());
    }
  }
}

SessionManager::~SessionManager() {
  {
    std::lock_guard lock(autosave_mu_);
    autosave_stop_ = true;
  }
  autosave_cv_.notify_all();
  if (autosave_.joinable()) autosave_.join();
  pause_all();
}

std::string SessionManager::next_id_locked() {
  if (next_number_ > kMaxSessionNumber) {
    throw DomainError(ErrorKind::kUnavailable,
                      "session ids are used up: the next would be s" + std::to_string(next_number_) +
                          ", beyond s" + std::to_string(kMaxSessionNumber) +
                          (data_dir_.empty() ? std::string()
                                             : " (" + (fs::path(data_dir_) / kNextIdFile).string() + ")"));
  }
  std::string id = "s";  // (not "s" + ...: GCC 12 warns a false -Wrestrict there)
  id += std::to_string(next_number_++);
  return id;
}

void SessionManager::reserve_slot_locked() const {
  if (static_cast<int>(sessions_.size()) + pending_ >= max_sessions_) {
    throw DomainError(ErrorKind::kTooMany, "at most " + std::to_string(max_sessions_) +
                            " sessions (--max-sessions); delete one first");
  }
}

namespace {

/// The preset-style document of a create request: preset, then overrides.
EngineSpec resolve_spec(const PresetStore& presets, const json& body, std::string& preset) {
  ObjectReader in(body, "");
  const int model = in.choice("model", {"edmd", "meanfield"});
  in.string("preset", preset);
  json doc;
  if (!preset.empty()) {
    doc = presets.load(preset);
    const std::string preset_model = doc.value("model", "");
    if (model >= 0 && preset_model != (model == 0 ? "edmd" : "meanfield")) {
      throw FieldError("model", std::string("got \"") + (model == 0 ? "edmd" : "meanfield") +
                                    "\" but preset \"" + preset + "\" is \"" + preset_model + "\"");
    }
  } else {
    doc = {{"model", model == 1 ? "meanfield" : "edmd"}};
  }
  EngineSpec spec;
  spec.model = doc["model"] == "meanfield" ? SessionModel::kMeanField : SessionModel::kEdmd;
  for (const std::string& meta : preset_metadata_keys())
    if (meta != "model") doc.erase(meta);
  if (const json* config = in.get("config")) {
    if (!config->is_object()) throw FieldError("config", "expected an object of preset keys");
    if (config->contains("model") && (*config)["model"] != doc["model"]) {
      throw FieldError("config.model", "got " + show_json((*config)["model"]) +
                                           ": the model is set by \"model\" or the preset");
    }
    doc.merge_patch(*config);
  }
  if (const json* seed = in.get("seed")) {
    if (!seed->is_number_unsigned() &&
        !(seed->is_number_integer() && seed->get<long long>() >= 0)) {
      throw FieldError("seed", "expected an integer >= 0, got " + show_json(*seed));
    }
    if (spec.model == SessionModel::kMeanField) {
      throw FieldError("seed", "the mean-field model is deterministic: no seed");
    }
    doc["seed"] = *seed;
  }
  in.number("sample_every", spec.sample_every);
  if (in.get("averages")) {
    if (spec.model == SessionModel::kMeanField)
      throw FieldError("averages", "the mean-field model has no time averages of collisions: "
                                   "allowed only for \"edmd\"");
    spec.looks = in.choice("averages", {"exact", "looks"}) == 1;
  }
  in.finish();
  doc.erase("model");
  spec.config = std::move(doc);
  return spec;
}

}  // namespace

void SessionManager::set_limits(std::uint64_t max_samples, long long max_disks,
                                std::uint64_t max_series_bytes) {
  std::lock_guard lock(mu_);
  max_samples_ = max_samples;
  max_disks_ = max_disks;
  // Sessions made before (the default one) move to the new budget.
  series_budget_ = std::make_shared<SeriesBudget>(max_series_bytes);
  for (auto& [n, s] : sessions_) {
    s->set_series_budget(series_budget_);
    s->set_disk_limit(max_disks_);
  }
}

std::shared_ptr<Session> SessionManager::create(const json& body) {
  if (!body.is_object()) throw DomainError(ErrorKind::kBadInput, "expected a JSON object");
  std::string id;
  {
    std::lock_guard lock(mu_);
    reserve_slot_locked();
    id = next_id_locked();  // may refuse: before the slot is taken
    ++pending_;
  }
  bool pending = true;  // the slot is counted in pending_ until the session is kept
  try {
    std::shared_ptr<Session> session;
    if (body.contains("state")) {
      if (body.size() != 1) {
        for (auto it = body.begin(); it != body.end(); ++it) {
          if (it.key() != "state") {
            throw DomainError(ErrorKind::kBadInput, it.key() + ": not allowed beside \"state\" (a saved session "
                                           "brings its own config)", it.key());
          }
        }
      }
      if (body["state"].is_object() && body["state"].contains("config")) {
        check_disk_count(body["state"]["config"], max_disks_, "state.config");
      }
      session = Session::restore(id, body["state"]);
    } else {
      std::string preset;
      EngineSpec spec = resolve_spec(presets_, body, preset);  // errors name top-level keys
      if (spec.model == SessionModel::kEdmd) check_disk_count(spec.config, max_disks_, "config");
      try {
        // The document's own checks (keys, types, ranges) answer at once;
        // the engine is built on the session's worker (a million disks take
        // seconds). A build done within kBuildWait answers as before, its
        // errors (e.g. disks that do not fit the box) a 400; a longer one
        // answers with the session still "building".
        check_config(spec);
        session = std::make_shared<Session>(id, preset, spec,
                                            [spec] { return make_engine(spec); });
        if (session->wait_built(kBuildWait)) {
          if (std::exception_ptr failed = session->build_error()) std::rethrow_exception(failed);
        }
      } catch (const FieldError& e) {
        // Keys inside the merged document are the config's keys.
        const std::string field = "config" + (e.field().empty() ? "" : "." + e.field());
        throw DomainError(ErrorKind::kBadInput, "config." + std::string(e.what()), field);
      } catch (const ConfigError& e) {
        const std::string field = e.issues().empty() ? "config" : "config." + e.issues()[0].field;
        throw DomainError(ErrorKind::kBadInput, std::string("config: ") + e.what(), field);
      }
    }
    {
      std::lock_guard lock(mu_);
      --pending_;
      pending = false;  // the session holds the slot now
      session->set_sample_limit(max_samples_);
      session->set_series_budget(series_budget_);
      session->set_disk_limit(max_disks_);
      session->enable_spill(spill_dir(), std::cerr);
      sessions_[session_number(id)] = session;
    }
    if (!data_dir_.empty()) persist_new(session);
    return session;
  } catch (...) {
    std::lock_guard lock(mu_);
    if (pending) --pending_;
    // A refused request does not use up an id (unless a later one was given
    // out meanwhile): ids stay s1, s2, ... in the order sessions were made.
    if (session_number(id) + 1 == next_number_) --next_number_;
    throw;
  }
}

void SessionManager::persist_new(const std::shared_ptr<Session>& session) {
  // Durable before confirmed: the session's file and the next id are on disk
  // before the 201, else the session is dropped and the answer is 503. (A
  // session still building is saved by the autosave once built; its id is
  // kept at once.)
  std::ostringstream log;
  bool ok = false;
  {
    std::lock_guard lock(persist_mu_);
    ok = save_locked(session, log) && save_next_id(log);
    if (!ok) {
      std::lock_guard lock2(mu_);
      sessions_.erase(session_number(session->id()));
      std::error_code ec;
      fs::remove(fs::path(data_dir_) / "sessions" / (session->id() + ".json"), ec);
      saved_fingerprint_.erase(session->id());
    }
  }
  if (ok) return;
  std::cerr << log.str();
  session->close();
  throw DomainError(ErrorKind::kUnavailable,
                    "--data-dir " + data_dir_ + ": " + save_problem() + "; no session was created");
}

std::shared_ptr<Session> SessionManager::get(const std::string& id) const {
  std::lock_guard lock(mu_);
  auto it = sessions_.find(session_number(id));
  if (it == sessions_.end() || it->second->id() != id) {
    throw DomainError(ErrorKind::kNotFound, "no session \"" + id + "\"", "id");
  }
  return it->second;
}

std::vector<std::shared_ptr<Session>> SessionManager::list() const {
  std::lock_guard lock(mu_);
  std::vector<std::shared_ptr<Session>> out;
  for (const auto& [n, s] : sessions_) out.push_back(s);
  return out;
}

void SessionManager::remove(const std::string& id) {
  std::shared_ptr<Session> session;
  {
    std::lock_guard lock(mu_);
    auto it = sessions_.find(session_number(id));
    if (it == sessions_.end() || it->second->id() != id) {
      throw DomainError(ErrorKind::kNotFound, "no session \"" + id + "\"", "id");
    }
    session = it->second;
  }
  if (!data_dir_.empty()) {
    // Its file goes first (under the persist lock, so that no autosave
    // writes it again): a file that cannot be removed would bring the
    // session back after a restart, so the session stays and it is a 503.
    std::lock_guard lock(persist_mu_);
    const fs::path file = fs::path(data_dir_) / "sessions" / (id + ".json");
    std::error_code ec;
    fs::remove(file, ec);
    if (ec) {
      note_problem(file.string() + " not removed: " + ec.message());
      throw DomainError(ErrorKind::kUnavailable, "--data-dir " + data_dir_ + ": " + save_problem() +
                                                     "; the session is kept");
    }
    saved_fingerprint_.erase(id);
    // Its rows go after it: a series without a document is never read.
    fs::remove(series_path(id), ec);
    series_kept_.erase(id);
    std::lock_guard lock2(mu_);
    sessions_.erase(session_number(id));
  } else {
    std::lock_guard lock(mu_);
    sessions_.erase(session_number(id));
  }
  session->close();  // outside the locks: joins the worker
}

std::size_t SessionManager::size() const {
  std::lock_guard lock(mu_);
  return sessions_.size();
}

void SessionManager::pause_all() {
  for (const auto& s : list()) {
    try {
      if (s->state() == SessionState::kRunning) s->pause();
    } catch (const DomainError&) {
      // finished in the meantime
    }
  }
}

int SessionManager::restore_all(std::ostream& log) {
  if (data_dir_.empty()) return 0;
  const fs::path dir = fs::path(data_dir_) / "sessions";
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  // The next id survives a restart, so that an id deleted before it is never
  // given to a new session (a script holding it would reach a stranger).
  {
    const fs::path counter = fs::path(data_dir_) / kNextIdFile;
    std::ifstream in(counter);
    std::string text;
    if (in && std::getline(in, text)) {
      // Digits only, at most one past the last id: anything else is reported
      // and the ids restart after the sessions found (never silently).
      const bool digits = !text.empty() && text.size() <= 19 &&
                          text.find_first_not_of("0123456789") == std::string::npos;
      const std::uint64_t n = digits ? std::stoull(text) : 0;
      if (digits && n <= kMaxSessionNumber + 1) {
        std::lock_guard lock(mu_);
        next_number_ = std::max<std::uint64_t>(next_number_, n);
      } else {
        log << "granserve: " << counter.string() << " holds \"" << text.substr(0, 40)
            << "\", not a session number up to " << kMaxSessionNumber + 1
            << "; ids continue after the sessions found\n";
      }
    }
  }
  int restored = 0;
  for (const fs::path& file : files) {
    const std::string id = file.stem().string();
    try {
      if (session_number(id) == 0) throw std::runtime_error("not a session id");
      json doc = read_json_file(file);
      if (doc.is_object() && doc.contains("config"))
        check_disk_count(doc["config"], max_disks_, "config");
      // The series beside it (documents of older granserves carry theirs).
      std::vector<double> series;
      std::uint64_t series_rows = 0;
      if (doc.is_object() && doc.contains("series_file")) {
        series = read_series_file(doc["series_file"], series_path(id), series_rows);
        doc.erase("series_file");
      }
      std::shared_ptr<Session> session = Session::restore(id, doc, std::move(series));
      const SeriesKept kept{session->series_epoch(), series_rows};
      std::lock_guard lock(mu_);
      const std::string print = session->fingerprint();
      session->set_sample_limit(max_samples_);
      session->set_series_budget(series_budget_);
      session->set_disk_limit(max_disks_);
      session->enable_spill(spill_dir(), std::cerr);
      sessions_[session_number(id)] = std::move(session);
      next_number_ = std::max(next_number_, session_number(id) + 1);
      saved_fingerprint_[id] = print;
      series_kept_[id] = kept;
      ++restored;
    } catch (const std::exception& e) {
      fs::path bad = file;
      bad += ".unreadable";
      fs::rename(file, bad, ec);
      if (fs::exists(series_path(id), ec)) {  // kept aside with it
        fs::path bad_series = series_path(id);
        bad_series += ".unreadable";
        fs::rename(series_path(id), bad_series, ec);
      }
      log << "granserve: cannot restore " << file.string() << ": " << e.what() << " (kept as "
          << bad.string() << ")\n";
    }
  }
  return restored;
}

bool SessionManager::save_locked(const std::shared_ptr<Session>& session, std::ostream& log) {
  const fs::path file = fs::path(data_dir_) / "sessions" / (session->id() + ".json");
  {
    std::lock_guard lock(mu_);
    const auto it = sessions_.find(session_number(session->id()));
    if (it == sessions_.end() || it->second != session) return true;  // deleted meanwhile
  }
  // Nothing to save yet, or ever: being built, or its build failed.
  if (!session->has_engine()) return true;
  try {
    const std::string print = session->fingerprint();
    const std::uint64_t epoch = session->series_epoch();
    std::uint64_t rows = 0;
    json doc = session->state_document(false, &rows);
    if (session->series_epoch() != epoch) return true;  // reset meanwhile: the next save
    // The rows since the last save, appended; all of them after a reset.
    const fs::path series = series_path(session->id());
    const auto kept = series_kept_.find(session->id());
    const std::uint64_t from =
        kept != series_kept_.end() && kept->second.epoch == epoch && kept->second.rows <= rows
            ? kept->second.rows
            : 0;
    std::vector<double> fresh;
    SeriesLayout layout;
    session->copy_rows(from, rows - from, fresh, &layout);
    if (session->series_epoch() != epoch) return true;
    const std::size_t width = static_cast<std::size_t>(layout.width());
    append_file_durably(series, from * width * sizeof(double),
                        std::string_view(reinterpret_cast<const char*>(fresh.data()),
                                         fresh.size() * sizeof(double)));
    doc["series_file"] = {{"file", series.filename().string()}, {"rows", rows}, {"width", width}};
    write_file_atomically(file, doc.dump());
    series_kept_[session->id()] = SeriesKept{epoch, rows};
    saved_fingerprint_[session->id()] = print;
    note_problem("");
    return true;
  } catch (const DomainError& e) {
    if (e.kind() == ErrorKind::kNotFound) return true;  // closed while being saved: deleted
    note_problem("session " + session->id() + " not saved to " + file.string() + ": " + e.what());
  } catch (const std::exception& e) {
    note_problem("session " + session->id() + " not saved to " + file.string() + ": " + e.what());
  }
  log << "granserve: " << save_problem() << " (the last saved copy is kept)\n";
  return false;
}

fs::path SessionManager::series_path(const std::string& id) const {
  return fs::path(data_dir_) / "sessions" / (id + ".series");
}

bool SessionManager::save(const std::shared_ptr<Session>& session, std::ostream& log) {
  if (data_dir_.empty()) return true;
  std::lock_guard lock(persist_mu_);
  return save_locked(session, log);
}

bool SessionManager::save_next_id(std::ostream& log) {
  std::uint64_t next = 0;
  {
    std::lock_guard lock(mu_);
    next = next_number_;
  }
  try {
    write_file_atomically(fs::path(data_dir_) / kNextIdFile, std::to_string(next) + "\n");
    return true;
  } catch (const std::exception& e) {
    note_problem(std::string("the next session id not saved: ") + e.what());
    log << "granserve: " << e.what() << ": ids may be given again after a restart\n";
    return false;
  }
}

void SessionManager::note_problem(const std::string& problem) {
  std::lock_guard lock(problem_mu_);
  problem_ = problem;
}

std::string SessionManager::save_problem() const {
  std::lock_guard lock(problem_mu_);
  if (!problem_.empty() && writable(fs::path(data_dir_) / "sessions")) problem_.clear();
  return problem_;
}

SessionManager::SaveCount SessionManager::save_all(std::ostream& log) {
  SaveCount count;
  if (data_dir_.empty()) return count;
  std::lock_guard lock(persist_mu_);
  for (const auto& session : list()) {
    if (save_locked(session, log)) {
      ++count.saved;
    } else {
      ++count.failed;
    }
  }
  save_next_id(log);
  return count;
}

void SessionManager::start_autosave(double seconds, std::ostream& log) {
  if (data_dir_.empty() || autosave_.joinable()) return;
  if (!(seconds > 0.0)) throw std::invalid_argument("autosave interval must be > 0 s");
  autosave_ = std::thread([this, seconds, &log] {
    // Rounds start `seconds` apart (not `seconds` after the last ended): a
    // kill loses at most the interval and the round in progress.
    const auto interval = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(seconds));
    auto next = std::chrono::steady_clock::now() + interval;
    std::unique_lock wait(autosave_mu_);
    while (!autosave_cv_.wait_until(wait, next, [this] { return autosave_stop_; })) {
      next = std::max(next + interval, std::chrono::steady_clock::now());
      wait.unlock();
      for (const auto& session : list()) {
        std::lock_guard lock(persist_mu_);
        const auto it = saved_fingerprint_.find(session->id());
        if (it != saved_fingerprint_.end() && it->second == session->fingerprint()) continue;
        save_locked(session, log);
      }
      wait.lock();
    }
  });
}

}  // namespace gran
