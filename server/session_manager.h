// The sessions of one granserve: ids, the --max-sessions bound, and
// persistence to --data-dir (every session saved on shutdown and restored at
// the next start, with the same id).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/presets.h"
#include "server/session.h"

namespace gran {

class SessionManager {
 public:
  /// `data_dir` empty: nothing is persisted.
  SessionManager(const PresetStore& presets, int max_sessions, std::string data_dir);
  ~SessionManager();
  SessionManager(const SessionManager&) = delete;
  SessionManager& operator=(const SessionManager&) = delete;

  /// POST /api/sessions: {"model", "preset", "config", "seed", "sample_every"}
  /// or {"state": state_document()}. Throws ApiError 400 naming the key,
  /// 429 when max_sessions sessions exist.
  std::shared_ptr<Session> create(const nlohmann::json& body);
  /// Throws ApiError 404.
  std::shared_ptr<Session> get(const std::string& id) const;
  /// Sorted by creation.
  std::vector<std::shared_ptr<Session>> list() const;
  /// Closes and forgets; throws ApiError 404.
  void remove(const std::string& id);
  std::size_t size() const;
  int max_sessions() const { return max_sessions_; }

  /// Loads data_dir/sessions/*.json; an unreadable file is reported to `log`
  /// and renamed *.json.unreadable (never deleted). Returns how many came back.
  int restore_all(std::ostream& log);
  /// Writes every session to data_dir/sessions/ID.json (atomically, by
  /// rename) and removes the files of sessions deleted since. Returns the count.
  int save_all(std::ostream& log);
  /// Stops every worker (sessions stay listed for save_all()).
  void pause_all();

 private:
  std::string next_id_locked();
  void reserve_slot_locked() const;

  const PresetStore& presets_;
  const int max_sessions_;
  const std::string data_dir_;
  mutable std::mutex mu_;
  std::map<std::uint64_t, std::shared_ptr<Session>> sessions_;  // by number: creation order
  std::uint64_t next_number_ = 1;
  int pending_ = 0;  // creations in progress (slots reserved)
  std::set<std::string> on_disk_;  // ids whose file came from or went to data_dir
};

/// "s12" -> 12; 0 when `id` is not of that form.
std::uint64_t session_number(const std::string& id);

}  // namespace gran
