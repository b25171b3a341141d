#include "server/sessions/replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/util/format.h"
#include "server/io/errors.h"

namespace gran {

namespace {

/// Cycles this close count as the same: the session's runs stop 1e-9
/// relative past their targets, and snap_cycle() (sample_series.h) reads
/// 1e-8 relative as on the grid.
double slack(double cycle) { return 1e-8 * std::max(1.0, std::fabs(cycle)); }

/// A replay's chunk of work, between two looks at the stop flag: at most
/// this many events (~0.02 to 0.1 s of the engine) or cycles.
constexpr std::uint64_t kReplayBudget = 200000;
constexpr double kReplayChunkCycles = 50.0;

std::string covered(const RunRecord& r) {
  return "the stored run of session " + r.session_id + " covers cycles " + shortest(r.first_cycle) +
         " to " + shortest(r.last_cycle) + " (its earliest checkpoint to its current cycle)";
}

}  // namespace

void check_replay_range(const RunRecord& record, double from, double to) {
  const auto inside = [&](double c) {
    return c >= record.first_cycle - slack(record.first_cycle) &&
           c <= record.last_cycle + slack(record.last_cycle);
  };
  if (!inside(from)) {
    throw DomainError(ErrorKind::kConflict, "from = " + shortest(from) + ": " + covered(record), "from");
  }
  if (!inside(to)) {
    throw DomainError(ErrorKind::kConflict, "to = " + shortest(to) + ": " + covered(record), "to");
  }
  if (to < from) {
    throw DomainError(ErrorKind::kBadInput,
                      "to = " + shortest(to) + ": allowed a cycle not below from = " + shortest(from),
                      "to");
  }
}

Replay::Replay(RunRecord record, std::function<bool()> stop)
    : record_(std::move(record)), stop_(std::move(stop)) {
  if (record_.checkpoints.empty()) throw std::logic_error("a replay needs a checkpoint");
}

Replay::~Replay() = default;

Snapshot Replay::at(double cycle) {
  if (!(cycle >= record_.first_cycle - slack(record_.first_cycle)) ||
      !(cycle <= record_.last_cycle + slack(record_.last_cycle))) {
    throw DomainError(ErrorKind::kConflict, "cycle " + shortest(cycle) + ": " + covered(record_));
  }
  const auto& list = record_.checkpoints;
  // The latest checkpoint at or before the cycle (the list is in cycle order).
  const auto after = std::upper_bound(
      list.begin(), list.end(), cycle + slack(cycle),
      [](double c, const std::shared_ptr<const Checkpoint>& cp) { return c < cp->cycle; });
  const std::size_t k = after == list.begin() ? 0 : static_cast<std::size_t>(after - list.begin()) - 1;
  const bool past = engine_ && engine_->cycle() > cycle + slack(cycle);
  if (!engine_ || k != loaded_ || past) {
    engine_ = load_engine(list[k]->spec, list[k]->saved);
    loaded_ = k;
    next_change_ = std::min(list[k]->changes, record_.changes.size());
    ++loads_;
  }
  // Live changes after the checkpoint (their own checkpoints were thinned).
  while (next_change_ < record_.changes.size() &&
         record_.changes[next_change_].cycle <= cycle + slack(cycle)) {
    const LiveChange& change = record_.changes[next_change_];
    advance_to(change.cycle);
    try {
      engine_->apply_live(change.set);
    } catch (const std::exception& e) {
      throw std::runtime_error("replay: the live change at cycle " + shortest(change.cycle) +
                               " cannot be applied: " + e.what());
    }
    ++next_change_;
    ++changes_applied_;
  }
  advance_to(cycle);
  return engine_->snapshot();
}

void Replay::advance_to(double cycle) {
  for (;;) {
    if (stop_ && stop_()) {
      throw DomainError(ErrorKind::kUnavailable, "the replay was cancelled: the server is stopping");
    }
    const bool done = engine_->advance(cycle, kReplayBudget, kReplayChunkCycles);
    // The samples the replay takes are not wanted; drop them as they come.
    scratch_.clear();
    engine_->take_rows(scratch_);
    if (done) return;
  }
}

}  // namespace gran
