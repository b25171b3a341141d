#include "server/session_manager.h"

#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>

#include "core/simulation.h"
#include "server/api_errors.h"
#include "server/json_reader.h"

namespace gran {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
// In the data dir beside sessions/: the number of the next session id.
constexpr const char* kNextIdFile = "next-session-number";
}  // namespace

std::uint64_t session_number(const std::string& id) {
  if (id.size() < 2 || id.size() > 19 || id[0] != 's') return 0;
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

SessionManager::~SessionManager() { pause_all(); }

std::string SessionManager::next_id_locked() {
  std::string id = "s";  // (not "s" + ...: GCC 12 warns a false -Wrestrict there)
  id += std::to_string(next_number_++);
  return id;
}

void SessionManager::reserve_slot_locked() const {
  if (static_cast<int>(sessions_.size()) + pending_ >= max_sessions_) {
    throw ApiError(429, "at most " + std::to_string(max_sessions_) +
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
  for (const char* meta : {"figure", "panel", "description", "paper", "caption"}) doc.erase(meta);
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
  in.finish();
  doc.erase("model");
  spec.config = std::move(doc);
  return spec;
}

}  // namespace

std::shared_ptr<Session> SessionManager::create(const json& body) {
  if (!body.is_object()) throw ApiError(400, "expected a JSON object");
  std::string id;
  {
    std::lock_guard lock(mu_);
    reserve_slot_locked();
    ++pending_;
    id = next_id_locked();
  }
  try {
    std::shared_ptr<Session> session;
    if (body.contains("state")) {
      if (body.size() != 1) {
        for (auto it = body.begin(); it != body.end(); ++it) {
          if (it.key() != "state") {
            throw ApiError(400, it.key() + ": not allowed beside \"state\" (a saved session "
                                           "brings its own config)", it.key());
          }
        }
      }
      session = Session::restore(id, body["state"]);
    } else {
      std::string preset;
      EngineSpec spec = resolve_spec(presets_, body, preset);  // errors name top-level keys
      std::unique_ptr<SessionEngine> engine;
      try {
        engine = make_engine(spec);
      } catch (const FieldError& e) {
        // Keys inside the merged document are the config's keys.
        const std::string field = "config" + (e.field().empty() ? "" : "." + e.field());
        throw ApiError(400, "config." + std::string(e.what()), field);
      } catch (const ConfigError& e) {
        const std::string field = e.issues().empty() ? "config" : "config." + e.issues()[0].field;
        throw ApiError(400, std::string("config: ") + e.what(), field);
      }
      spec.config = engine->config();
      session = std::make_shared<Session>(id, preset, spec, std::move(engine));
    }
    std::lock_guard lock(mu_);
    --pending_;
    sessions_[session_number(id)] = session;
    return session;
  } catch (...) {
    std::lock_guard lock(mu_);
    --pending_;
    // A refused request does not use up an id (unless a later one was given
    // out meanwhile): ids stay s1, s2, ... in the order sessions were made.
    if (session_number(id) + 1 == next_number_) --next_number_;
    throw;
  }
}

std::shared_ptr<Session> SessionManager::get(const std::string& id) const {
  std::lock_guard lock(mu_);
  auto it = sessions_.find(session_number(id));
  if (it == sessions_.end() || it->second->id() != id) {
    throw ApiError(404, "no session \"" + id + "\"", "id");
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
      throw ApiError(404, "no session \"" + id + "\"", "id");
    }
    session = std::move(it->second);
    sessions_.erase(it);
  }
  session->close();  // outside the lock: joins the worker
}

std::size_t SessionManager::size() const {
  std::lock_guard lock(mu_);
  return sessions_.size();
}

void SessionManager::pause_all() {
  for (const auto& s : list()) {
    try {
      if (s->state() == SessionState::kRunning) s->pause();
    } catch (const ApiError&) {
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
    std::ifstream in(fs::path(data_dir_) / kNextIdFile);
    std::uint64_t n = 0;
    if (in >> n) {
      std::lock_guard lock(mu_);
      next_number_ = std::max<std::uint64_t>(next_number_, n);
    }
  }
  int restored = 0;
  for (const fs::path& file : files) {
    const std::string id = file.stem().string();
    try {
      if (session_number(id) == 0) throw std::runtime_error("not a session id");
      json doc = read_json_file(file);
      std::shared_ptr<Session> session = Session::restore(id, doc);
      std::lock_guard lock(mu_);
      sessions_[session_number(id)] = std::move(session);
      next_number_ = std::max(next_number_, session_number(id) + 1);
      on_disk_.insert(id);
      ++restored;
    } catch (const std::exception& e) {
      fs::path bad = file;
      bad += ".unreadable";
      fs::rename(file, bad, ec);
      log << "granserve: cannot restore " << file.string() << ": " << e.what() << " (kept as "
          << bad.string() << ")\n";
    }
  }
  return restored;
}

int SessionManager::save_all(std::ostream& log) {
  if (data_dir_.empty()) return 0;
  const fs::path dir = fs::path(data_dir_) / "sessions";
  std::error_code ec;
  fs::create_directories(dir, ec);
  int saved = 0;
  std::set<std::string> written;
  for (const auto& session : list()) {
    const fs::path file = dir / (session->id() + ".json");
    fs::path tmp = file;
    tmp += ".tmp";
    try {
      const std::string text = session->state_document(true).dump();
      {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        out.flush();
        if (!out) throw std::runtime_error("write failed");
      }
      fs::rename(tmp, file);
      written.insert(session->id());
      ++saved;
    } catch (const std::exception& e) {
      log << "granserve: cannot save session " << session->id() << " to " << file.string()
          << ": " << e.what() << "\n";
    }
  }
  std::lock_guard lock(mu_);
  for (const std::string& id : on_disk_) {
    if (!written.count(id)) fs::remove(dir / (id + ".json"), ec);
  }
  on_disk_ = written;
  std::ofstream next(fs::path(data_dir_) / kNextIdFile, std::ios::trunc);
  next << next_number_ << "\n";
  if (!next) {
    log << "granserve: cannot write " << (fs::path(data_dir_) / kNextIdFile).string()
        << ": ids of deleted sessions may be given again after a restart\n";
  }
  return saved;
}

}  // namespace gran
