// Replays a stretch of a session's stored run with a fresh engine, never the
// session's own: the live session keeps running undisturbed, and the replay
// runs on the caller's thread.
//
// The state at cycle c comes from the latest checkpoint at or before c
// (server/sessions/checkpoints.h), advanced to c the way the session's worker
// advances (SessionEngine::advance, which ends a hair past c). When a replay
// passes a checkpoint, it reloads from it: that is how a live change (each
// is followed by a checkpoint) takes effect at the very state where it
// happened. A live change whose checkpoint was thinned away is applied
// (apply_live) when the replay reaches its cycle.
//
// The engine is deterministic and a saved state continues bit-identically,
// so a replayed state equals the session's own at the same cycle up to the
// round-off of where the last chunk ended: the session's chunks and the
// replay's split the run differently, so their last step's end time differs
// in the last bits (positions by ~1e-15 relative, see tests/http/movie_api_test.cpp).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/edmd/snapshot.h"
#include "server/sessions/checkpoints.h"
#include "server/sessions/session.h"
#include "server/sessions/session_engine.h"

namespace gran {

/// What a replay needs of a session, copied under its lock (Session::run_record()).
struct RunRecord {
  std::string session_id;
  std::string preset;  ///< "" when the session has none
  std::vector<std::shared_ptr<const Checkpoint>> checkpoints;  ///< oldest first, not empty
  std::vector<LiveChange> changes;  ///< every live change since t = 0, oldest first
  double first_cycle = 0.0;  ///< the earliest checkpoint's cycle
  double last_cycle = 0.0;   ///< the session's cycle when copied (as its status shows it)
};

/// Checks that from and to lie within what `record` covers (DomainError
/// kConflict naming the field and the cycles there are) and that to is not
/// below from (kBadInput).
void check_replay_range(const RunRecord& record, double from, double to);

class Replay {
 public:
  /// `stop` is polled between chunks of work (~50 cycles or ~2e5 events):
  /// when it returns true, at() throws DomainError kUnavailable.
  Replay(RunRecord record, std::function<bool()> stop);
  ~Replay();
  Replay(const Replay&) = delete;
  Replay& operator=(const Replay&) = delete;

  /// The state at `cycle` (within the record's range). Cheapest with
  /// non-decreasing cycles: each call goes on from the last one. Throws
  /// DomainError kConflict outside the range, std::runtime_error when the
  /// engine fails.
  Snapshot at(double cycle);

  /// How many times a checkpoint was loaded, and live changes applied
  /// without one (for tests).
  int loads() const { return loads_; }
  int changes_applied() const { return changes_applied_; }

 private:
  void advance_to(double cycle);

  RunRecord record_;
  std::function<bool()> stop_;
  std::unique_ptr<SessionEngine> engine_;
  std::size_t loaded_ = 0;       // the checkpoint engine_ was loaded from
  std::size_t next_change_ = 0;  // the first live change engine_ does not include
  std::vector<double> scratch_;
  int loads_ = 0;
  int changes_applied_ = 0;
};

}  // namespace gran
