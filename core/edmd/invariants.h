// Invariant checker of the event-driven engine (Box2D's b2Validate idea):
// callable from tests and from Simulation::check_invariants().
//
// Checks, at the current time t_now:
//   - no disk overlaps another, a wall, the base or a barrier by more than
//     `tolerance` (relative to the contact distance / radius): round-off only;
//   - time is monotonic: every disk's local time <= t_now <= every scheduled
//     event time, and t_now >= the time of the previous check;
//   - the queue is consistent: its internal structure holds, every disk has
//     exactly its event's time as key, every disk-disk event names a real
//     partner;
//   - the grid is consistent: each disk is in the cell that holds its centre
//     (within tolerance), and every cell list links back correctly.
#pragma once

#include <string>
#include <vector>

#include "core/edmd/cell_grid.h"
#include "core/edmd/drive.h"
#include "core/edmd/event_queue.h"
#include "core/edmd/predict.h"
#include "core/edmd/system.h"

namespace gran {

/// Read-only view of the engine's state for the checker.
struct EngineView {
  const System* sys = nullptr;
  const CellGrid* grid = nullptr;
  const EventQueue* queue = nullptr;
  const std::vector<EventRecord>* events = nullptr;  ///< at the queue's times
  const BaseMotion* base = nullptr;  ///< null when periodic in z (no base)
  const std::vector<BarrierGeom>* barriers = nullptr;
  double t_now = 0.0;
  double t_previous_check = 0.0;
  double box_width = 0.0;
  double box_height = 0.0;
  bool periodic_x = false;
  bool periodic_z = false;
};

/// Every violated invariant, one line each; empty when all hold.
/// `tolerance` is relative (1e-9: overlaps up to 1e-9 of a contact distance).
std::vector<std::string> check_invariants(const EngineView& view, double tolerance = 1e-9);

}  // namespace gran
