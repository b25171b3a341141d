// The sessions of one granserve: ids, the --max-sessions bound, and
// persistence to --data-dir, restored at the next start with the same ids.
//
// WHAT IS SAVED WHEN (docs/api.md, "Limits and guarantees"). Every file is
// written atomically (server/io/atomic_file.h): a failed save keeps the last good
// copy. A session is saved when it is created (or restored) and when it is
// paused; its file is removed when it is deleted; the next id is saved with
// each creation and deletion. While sessions run, the autosave thread saves
// every session whose state changed since its last save, every
// `autosave_seconds` of wall time, so a crash or a SIGKILL loses at most that
// interval of a run. On a clean stop every session is saved once more.
//
// A session is two files: DIR/sessions/ID.json, its document without the
// series (small: config, engine state, changes, checkpoints) and
// "series_file": {"file", "rows", "width"}; and DIR/sessions/ID.series, the
// series' rows as raw doubles, append-only. A save appends the rows since
// the last one (a copy of just those, under the session's lock for as long
// as the copy takes) and syncs them before the document counting them is
// renamed into place, so a document never counts rows its file lacks.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/io/presets.h"
#include "server/sessions/session.h"

namespace gran {

/// How long create() waits for a new session's engine to be built before it
/// answers with the session still building (a million disks take seconds;
/// the presets' systems milliseconds).
inline constexpr std::chrono::milliseconds kBuildWait{500};

class SessionManager {
 public:
  /// `data_dir` empty: nothing is persisted.
  SessionManager(const PresetStore& presets, int max_sessions, std::string data_dir);
  ~SessionManager();
  SessionManager(const SessionManager&) = delete;
  SessionManager& operator=(const SessionManager&) = delete;

  /// POST /api/sessions: {"model", "preset", "config", "seed", "sample_every"}
  /// or {"state": state_document()}. Throws DomainError 400 naming the key,
  /// 429 when max_sessions sessions exist.
  std::shared_ptr<Session> create(const nlohmann::json& body);
  /// Throws DomainError 404.
  std::shared_ptr<Session> get(const std::string& id) const;
  /// Sorted by creation.
  std::vector<std::shared_ptr<Session>> list() const;
  /// Closes and forgets; throws DomainError 404.
  void remove(const std::string& id);
  std::size_t size() const;
  int max_sessions() const { return max_sessions_; }

  /// Bounds on what one session may hold (--max-samples, --max-disks); new
  /// and restored sessions get them. A creation with more disks is a 400.
  /// Per session: samples and disks; for all sessions together: the bytes
  /// of their series (a run pauses when they are used up).
  void set_limits(std::uint64_t max_samples, long long max_disks, std::uint64_t max_series_bytes);
  /// The bytes the series of every session hold now.
  std::int64_t series_bytes() const { return series_budget_->used(); }

  /// Loads data_dir/sessions/*.json; an unreadable file is reported to `log`
  /// and renamed *.json.unreadable (never deleted). Returns how many came back.
  int restore_all(std::ostream& log);

  struct SaveCount {
    int saved = 0;
    int failed = 0;  ///< each reported to the log; their old files are kept
  };
  /// Writes every session to data_dir/sessions/ID.json (atomically) and the
  /// next id. Never removes a file of a listed session.
  SaveCount save_all(std::ostream& log);
  /// Saves one session now (e.g. after a pause); false (and a line in `log`)
  /// when it could not be written. Nothing without a data dir.
  bool save(const std::shared_ptr<Session>& session, std::ostream& log);
  /// The last write to the data dir that failed, while no later save has
  /// succeeded; "" when it takes writes (GET /api/health: "degraded").
  std::string save_problem() const;
  /// Starts the autosave thread (with a data dir only): every `seconds` of
  /// wall time, each session whose state changed since its last save is
  /// saved. Stopped by the destructor.
  void start_autosave(double seconds, std::ostream& log);
  /// Stops every worker (sessions stay listed for save_all()).
  void pause_all();

 private:
  std::string next_id_locked();
  void reserve_slot_locked() const;

  const PresetStore& presets_;
  const int max_sessions_;
  const std::string data_dir_;
  /// Where sessions spill old samples: the data dir, else the temporary dir.
  const std::string& spill_dir() const { return data_dir_; }
  /// DIR/sessions/ID.series: the rows of the session's series (see above).
  std::filesystem::path series_path(const std::string& id) const;
  mutable std::mutex mu_;
  std::map<std::uint64_t, std::shared_ptr<Session>> sessions_;  // by number: creation order
  std::uint64_t next_number_ = 1;
  int pending_ = 0;  // creations in progress (slots reserved)
  std::uint64_t max_samples_ = UINT64_MAX;
  long long max_disks_ = 1LL << 62;
  std::shared_ptr<SeriesBudget> series_budget_ = std::make_shared<SeriesBudget>(UINT64_MAX >> 1);
  // Persistence: file writes and removals are serialized by persist_mu_, and
  // a session is written only while it is still listed, so a save racing a
  // DELETE never brings the deleted session back.
  bool save_locked(const std::shared_ptr<Session>& session, std::ostream& log);
  bool save_next_id(std::ostream& log);
  /// Saves a session just created, or drops it and throws 503 (unavailable).
  void persist_new(const std::shared_ptr<Session>& session);
  void note_problem(const std::string& problem);
  std::mutex persist_mu_;
  std::map<std::string, std::string> saved_fingerprint_;  // id -> what its file holds
  // What DIR/sessions/ID.series holds: its rows are the first `rows` of the
  // session's series of `epoch` (a reset starts another). Under persist_mu_.
  struct SeriesKept {
    std::uint64_t epoch = 0;
    std::uint64_t rows = 0;
  };
  std::map<std::string, SeriesKept> series_kept_;
  mutable std::mutex problem_mu_;
  mutable std::string problem_;
  std::thread autosave_;
  std::mutex autosave_mu_;
  std::condition_variable autosave_cv_;
  bool autosave_stop_ = false;
};

/// "s12" -> 12; 0 when `id` is not of that form.
std::uint64_t session_number(const std::string& id);
/// The largest session number: s999999999999999999, 19 characters. A
/// server whose counter passes it answers 503 to a create.
inline constexpr std::uint64_t kMaxSessionNumber = 999'999'999'999'999'999ULL;

}  // namespace gran
