// Saved engine states along a session's run, so that a fresh engine can
// replay any stretch of it (server/sessions/replay.h, GET .../movie) while
// the session itself goes on undisturbed.
//
// WHEN. The session's worker takes one (SessionEngine::save(), on the worker
// thread) at the start of every run, right after every live change, after a
// restore and a reset, and, while a run goes on, whenever kCheckpointSeconds
// of the worker's wall time have passed since the last one, so that a replay
// never re-simulates more than about that much before its first frame. A
// state equal to the newest checkpoint (same events, same live changes) is
// not taken twice. Models without particles (the mean field) take none.
//
// HOW MUCH. At most kMaxCheckpoints checkpoints and kMaxCheckpointBytes
// bytes per session. Beyond either, the oldest half is thinned (every other
// one dropped, the earliest always kept), repeatedly: the whole run stays
// covered, ever more coarsely at its start. A replay that passes a live
// change whose checkpoint was thinned away applies the change itself.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/sessions/session_engine.h"

namespace gran {

inline constexpr std::size_t kMaxCheckpoints = 256;
inline constexpr std::size_t kMaxCheckpointBytes = std::size_t{64} << 20;
/// Worker wall time between two checkpoints of a run that goes on.
inline constexpr double kCheckpointSeconds = 10.0;

/// One saved state of a session's engine.
struct Checkpoint {
  double cycle = 0.0;        ///< the engine's cycle() when it was taken
  double t = 0.0;            ///< and its time()
  std::uint64_t events = 0;  ///< and its events()
  /// How many of the session's live changes (oldest first) the state
  /// includes: the replay applies those after them itself.
  std::size_t changes = 0;
  EngineSpec spec;    ///< model, sample_every and the config in force (live values included)
  std::string saved;  ///< SessionEngine::save(), for load_engine()

  /// What it holds in memory, roughly: the saved state and the config.
  std::size_t bytes() const;
};

/// The checkpoints of one session, oldest first, under its memory bounds.
/// Not thread-safe (the session guards it).
class CheckpointStore {
 public:
  explicit CheckpointStore(std::size_t max_bytes = kMaxCheckpointBytes,
                           std::size_t max_count = kMaxCheckpoints);

  /// Appends `checkpoint` (its cycle not below the newest one's), then thins.
  /// One that alone exceeds max_bytes is not kept: too_large() says so.
  void add(std::shared_ptr<const Checkpoint> checkpoint);
  void clear();

  const std::vector<std::shared_ptr<const Checkpoint>>& list() const { return list_; }
  const Checkpoint* newest() const { return list_.empty() ? nullptr : list_.back().get(); }
  std::size_t bytes() const { return bytes_; }
  std::size_t max_bytes() const { return max_bytes_; }
  /// The size of a state that could not be kept because it alone exceeds
  /// max_bytes (0: none); cleared by clear().
  std::size_t too_large() const { return too_large_; }

 private:
  void thin();

  std::size_t max_bytes_, max_count_;
  std::vector<std::shared_ptr<const Checkpoint>> list_;
  std::size_t bytes_ = 0;
  std::size_t too_large_ = 0;
};

/// A copy of `list` thinned (as CheckpointStore does) to at most `max_count`
/// checkpoints and `max_bytes` bytes: what a saved session document keeps.
std::vector<std::shared_ptr<const Checkpoint>> thinned(
    std::vector<std::shared_ptr<const Checkpoint>> list, std::size_t max_bytes,
    std::size_t max_count);

}  // namespace gran
