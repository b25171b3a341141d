// A session as a JSON document: fingerprint(), state_document() (what GET
// .../state, --data-dir files and POST {"state": ...} carry) and restore(),
// which checks every field of an untrusted document before it builds a
// session (docs/api.md, "Saving and restoring").
#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "core/util/format.h"
#include "core/util/never.h"
#include "server/io/base64.h"
#include "server/io/errors.h"
#include "server/io/json_reader.h"
#include "server/sessions/session.h"

namespace gran {

using nlohmann::json;

namespace {

SessionState parse_state(const std::string& s) {
  for (SessionState st : {SessionState::kIdle, SessionState::kRunning, SessionState::kPaused,
                          SessionState::kFinished, SessionState::kFailed}) {
    if (s == to_string(st)) return st;
  }
  throw FieldError("state.state", "got \"" + s +
                                      "\": allowed idle, running, paused, finished, failed");
}

/// The checkpoints of a document, each loaded once to check it (a damaged
/// one is refused here, not when a movie needs it).
std::vector<std::shared_ptr<const Checkpoint>> read_checkpoints(const json& list,
                                                                const EngineSpec& session,
                                                                std::size_t changes,
                                                                double last_cycle) {
  if (!list.is_array()) throw FieldError("state.checkpoints", "expected a list");
  if (session.model != SessionModel::kEdmd && !list.empty()) {
    throw FieldError("state.checkpoints", "only edmd sessions have checkpoints");
  }
  if (list.size() > kMaxCheckpoints) {
    throw FieldError("state.checkpoints", "got " + std::to_string(list.size()) +
                                              ": allowed at most " + std::to_string(kMaxCheckpoints));
  }
  std::vector<std::shared_ptr<const Checkpoint>> out;
  for (const json& item : list) {
    ObjectReader r(item, "state.checkpoints");
    auto c = std::make_shared<Checkpoint>();
    r.number("cycle", c->cycle);
    r.number("t", c->t);
    r.unsigned_integer("events", c->events);
    std::uint64_t included = 0;
    r.unsigned_integer("changes", included);
    if (included > changes) {
      throw FieldError("state.checkpoints.changes",
                       "got " + std::to_string(included) + ": the document has " +
                           std::to_string(changes) + " live changes");
    }
    c->changes = static_cast<std::size_t>(included);
    const json* config = r.get("config");
    if (!config || !config->is_object()) throw FieldError("state.checkpoints.config", "expected an object");
    c->spec = session;
    c->spec.config = *config;
    std::string text;
    r.string("engine", text);
    r.finish();
    try {
      c->saved = base64_decode(text);
    } catch (const std::invalid_argument& e) {
      throw FieldError("state.checkpoints.engine", e.what());
    }
    try {
      const std::unique_ptr<SessionEngine> engine = load_engine(c->spec, c->saved);
      if (engine->cycle() != c->cycle || engine->events() != c->events) {
        throw std::runtime_error("its cycle or events differ from the state's");
      }
    } catch (const FieldError& e) {
      throw FieldError("state.checkpoints.config" + (e.field().empty() ? "" : "." + e.field()), e.what());
    } catch (const std::exception& e) {
      throw FieldError("state.checkpoints.engine", std::string("cannot be loaded: ") + e.what());
    }
    if (!out.empty() && c->cycle < out.back()->cycle) {
      throw FieldError("state.checkpoints.cycle", "the checkpoints must come in the order of their cycles");
    }
    if (c->cycle > last_cycle) {
      throw FieldError("state.checkpoints.cycle", "got " + shortest(c->cycle) +
                                                      ": after the state's own cycle " + shortest(last_cycle));
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

std::string Session::fingerprint() const {
  std::lock_guard lock(mu_);
  return std::to_string(version_) + "/" + std::to_string(events_) + "/" +
         std::to_string(rows_.size()) + "/" + std::to_string(changes_.size()) + "/" +
         std::to_string(std::hash<std::string>{}(config_cache_.dump()));
}

json Session::state_document(bool with_samples, std::uint64_t* rows_in_doc) {
  EngineSaved at = save_engine();
  if (rows_in_doc) *rows_in_doc = at.rows;
  std::lock_guard lock(mu_);
  json doc = {
      {"format", kStateFormat},
      {"version", kStateVersion},
      {"id", id_},
      {"model", to_string(spec_.model)},
      {"preset", preset_.empty() ? json() : json(preset_)},
      {"sample_every", spec_.sample_every},
      {"averages", spec_.model == SessionModel::kEdmd ? json(spec_.looks ? "looks" : "exact") : json()},
      {"config", at.config},
      {"state", to_string(state_)},
      {"error", error_.empty() ? json() : json(error_)},
      {"run",
       {{"requested_cycles", requested_cycles_ ? json(*requested_cycles_) : json()},
        {"start_cycle", start_cycle_},
        {"target_cycle", json_number(target_cycle_)},
        {"wall_seconds", run_wall_seconds_},
        {"cpu_seconds", cpu_seconds_}}},
      {"t", at.t},
      {"cycle", snap_cycle(at.cycle, spec_.sample_every, at.cycle)},
      {"events", at.events},
      {"engine", base64_encode(at.saved)},
  };
  // The live changes in the saved state (a later one is not in it).
  json changes = json::array();
  for (std::size_t k = 0; k < std::min(at.changes, changes_.size()); ++k) {
    changes.push_back(live_change_json(changes_[k]));
  }
  doc["changes"] = changes;
  json checkpoints = json::array();
  for (const auto& c : thinned(checkpoints_.list(), kDocumentCheckpointBytes, kDocumentCheckpoints)) {
    if (c->events > at.events || c->changes > at.changes) continue;  // after the saved state
    checkpoints.push_back({{"cycle", c->cycle},
                           {"t", c->t},
                           {"events", c->events},
                           {"changes", c->changes},
                           {"config", c->spec.config},
                           {"engine", base64_encode(c->saved)}});
  }
  doc["checkpoints"] = checkpoints;
  if (with_samples) {
    std::vector<double> flat;
    rows_.copy(0, std::min<std::uint64_t>(at.rows, rows_.size()), flat);
    json rows = json::array();
    rows.get_ref<json::array_t&>().reserve(flat.size());
    for (double x : flat) rows.push_back(json_number(x));
    doc["series"] = {{"width", rows_.width()}, {"columns", layout_.columns()}, {"rows", rows}};
  }
  return doc;
}

std::unique_ptr<Session> Session::restore(std::string id, const json& doc,
                                          std::vector<double> series) {
  try {
    ObjectReader in(doc, "state");
    in.ignore({"id", "t", "cycle", "events"});
    std::string format, model_name, state_name = "idle", engine_text;
    in.string("format", format);
    if (format != kStateFormat) {
      throw FieldError("state.format", "got \"" + format + "\": allowed \"" + kStateFormat + "\"");
    }
    int version = 0;
    in.integer("version", version, 1, kStateVersion);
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
    // Documents before the key: exact (their engine state keeps its own mode).
    if (const json* a = in.get("averages"); a && !a->is_null())
      spec.looks = in.choice("averages", {"exact", "looks"}) == 1;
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
    std::vector<double> flat = std::move(series);
    if (flat.size() % static_cast<std::size_t>(layout.width()) != 0) {
      throw FieldError("state.series", std::to_string(flat.size()) +
                                           " numbers kept beside the document: not whole rows of " +
                                           std::to_string(layout.width()));
    }
    if (const json* series = in.get("series")) {
      flat.clear();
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
    std::vector<std::shared_ptr<const Checkpoint>> checkpoints;
    if (const json* list = in.get("checkpoints")) {
      checkpoints = read_checkpoints(*list, spec, changes.size(), engine->cycle());
    }
    in.finish();

    std::unique_ptr<Session> session(new Session(std::move(id), preset, spec));
    session->spec_.config = engine->config();
    session->rows_.clear(layout.width());
    session->rows_.append(flat);
    session->changes_ = std::move(changes);
    for (auto& c : checkpoints) session->checkpoints_.add(std::move(c));
    // The restored state itself, unless it is the newest checkpoint already.
    const Checkpoint* newest = session->checkpoints_.newest();
    if (engine->has_snapshot() &&
        !(newest && newest->events == engine->events() && newest->changes == session->changes_.size())) {
      auto here = std::make_shared<Checkpoint>();
      here->cycle = engine->cycle();
      here->t = engine->time();
      here->events = engine->events();
      here->changes = session->changes_.size();
      here->spec = spec;
      here->spec.config = engine->config();
      here->saved = std::move(saved);
      session->checkpoints_.add(std::move(here));
    }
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
