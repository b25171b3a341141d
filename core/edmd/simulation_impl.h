// The state of the event-driven engine (Simulation's pImpl), shared by the
// files that implement it: simulation.cpp, initial_state.cpp and
// simulation_state.cpp. Private to core/edmd; include simulation.h instead.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/edmd/cell_grid.h"
#include "core/edmd/drive.h"
#include "core/edmd/event_queue.h"
#include "core/edmd/invariants.h"
#include "core/edmd/observers.h"
#include "core/edmd/pair_scan.h"
#include "core/edmd/predict.h"
#include "core/edmd/simulation.h"
#include "core/edmd/system.h"
#include "core/util/never.h"

namespace gran {

inline constexpr double kCellSlack = 1.0 + 1e-9;
// Cell-crossing hysteresis, as a fraction of the largest diameter: a disk
// changes cell only once its centre is this far beyond the boundary, so a
// disk sitting on a boundary (resting on the base at row 0's top, say)
// cannot cross back and forth at one instant when the crossing times round
// to the current time. Two disks each this far outside their cells stay
// within the cells' slack (1e-9 diameter): no contact is ever missed.
inline constexpr double kCellHysteresis = 0.25e-9;
inline constexpr double kCellSpacingFactor = 0.5;
// The adaptive cell side (check_cell_side()): every kCellCheckEvents events
// (at least 64 per disk) the grid measures the density a disk sees around
// it, rho = (mean number of other disks in the 3 x 3 cells around its own) /
// their area, and aims at cells
// holding kCellTargetMates other disks on average, s = sqrt(target / rho):
// dense clusters at the base get small cells (few pair checks per event),
// a dilute gas large ones (few crossings). It moves by at most a factor 2
// per check and only by more than kCellChangeRatio, so that it settles.
inline constexpr std::uint64_t kCellCheckEvents = 1u << 16;
inline constexpr double kCellTargetMates = 0.35;
inline constexpr double kCellChangeRatio = 1.25;
// Up to this many disks in a box with no periodic side, the adaptive grid is
// no grid: one cell, every prediction tests all other disks in one SIMD pass
// (earliest_contact_all()), and there are no cell crossings. Measured on
// panels4-C scaled in width and count (docs/performance.md): all pairs ran
// 1.4x the adaptive cells' speed at 90 disks, 1.06x at 180, 0.8x at 270.
inline constexpr std::uint32_t kAllPairsDisks = 200;

struct Simulation::Impl {
  SimConfig cfg;
  SamplingDef sampling;

  System sys;
  CellGrid grid;
  EventQueue queue;
  std::vector<EventRecord> ev;  // ev[i]: disk i's earliest event, at queue.time_of(i)
  std::vector<double> loaded_time;  // while a state loads: each disk's event time
  // ev_pair[i]: the earliest disk-disk event among the pairs disk i scanned
  // since its last full prediction, with the partner's counter. A cell
  // crossing does not change a trajectory, so this best pair stays valid
  // while the partner's counter is unchanged, and the crossing scans only
  // the cells that came into reach (predict_after_crossing()).
  struct BestPair {
    static constexpr std::uint32_t kNone = 0xffffffffu;     ///< no pair meets
    static constexpr std::uint32_t kUnknown = 0xfffffffeu;  ///< a state before version 5
    double time = kNever;
    std::uint32_t j = kNone;
    std::uint32_t counter = 0;
  };
  std::vector<BestPair> ev_pair;
  // All pairs: a box with no grid to speak of (one column and at most two
  // rows, no periodic side; for few disks, kAllPairsDisks, one cell) tests
  // each disk against every other in one SIMD pass (earliest_contact_all())
  // on a structure-of-arrays copy of the trajectories, with no gather
  // through the cell lists. The copy of a disk is refreshed whenever it is
  // predicted (a changed trajectory always is) and, for the partner of a
  // collision, before the first of the two predictions; predict_all() and a
  // load refresh all. A crossing between two rows brings no new candidate:
  // the best pair stands while valid.
  bool all_pairs = false;
  // The adaptive grid's choice of all pairs (few disks, no periodic side),
  // made when the engine is built and kept in its state; all_pairs is the
  // grid built that way (or a fixed side that happens to give one column).
  bool all_pairs_chosen = false;
  struct Trajectories {
    std::vector<double> x, z, vx, vz, t, r;
    void resize(std::size_t n) {  // padded for the kernel's last vector
      for (auto* v : {&x, &z, &vx, &vz, &t, &r}) v->assign(padded_size(n), 0.0);
    }
    void clear() {
      for (auto* v : {&x, &z, &vx, &vz, &t, &r}) *v = {};
    }
    void set(std::uint32_t i, const Kinematics& k, double radius) {
      x[i] = k.x;
      z[i] = k.z;
      vx[i] = k.vx;
      vz[i] = k.vz;
      t[i] = k.t;
      r[i] = radius;
    }
    std::size_t memory_bytes() const { return 6 * sizeof(double) * x.capacity(); }
  };
  Trajectories traj;
  void refresh_trajectory(std::uint32_t i) {
    if (all_pairs) traj.set(i, sys.kin[i], sys.radius(i));
  }
  void refresh_all_trajectories() {
    for (std::uint32_t i = 0; all_pairs && i < sys.size(); ++i) refresh_trajectory(i);
  }
  /// The copy differs from the records (an invariant; empty when it holds).
  std::vector<std::string> trajectory_copy_problems() const;

  BaseMotion base;
  bool has_base = true;  // false when periodic in z
  std::vector<BarrierGeom> barriers;
  std::vector<std::uint16_t> col_bar_lo, col_bar_hi;  // barrier range per column
  std::uint32_t barrier_rows = 0;                     // rows r < this may touch a barrier
  double r_max = 0.0;
  double cross_eps = 0.0;  // cell-crossing hysteresis, cm
  double cell_side = 0.0;  // requested cell side, cm (0: build_grid's first guess)
  double v0 = 1.0;
  double v_elastic_base = 0.0;

  double t_now = 0.0;
  std::uint64_t n_events = 0;
  double t_prev_check = 0.0;
  double t_validated = 0.0;  // GRAN_VALIDATE's last check; not state (not in the visitor)

  // Drive: cycle(t) = cyc_ref + nu (t - t_ref).
  double cyc_ref = 0.0, t_ref = 0.0, nu = 0.0;
  bool pending_drive = false;
  double pending_amplitude = 0.0, pending_frequency = 0.0, t_change = kNever;

  // Sampling clocks, in seconds (dt mode) or cycles.
  double next_sample_clock = 0.0;
  double next_look_clock = 0.0;
  std::uint64_t sample_k = 0, look_k = 0;
  std::vector<OccupationSample> samples;

  Observers obs;

  // Stall detection.
  std::uint64_t stall_window = 1000000;
  std::uint64_t stall_count = 0;
  double stall_t = 0.0;

  // ------------------------------------------------------------- set-up
  void init(const SimConfig& c, const SamplingDef& s);
  void build_geometry();
  void build_grid();
  /// Advances every disk to t_now, rebuilds the grid for cell_side and
  /// re-predicts every event.
  void rebuild_grid();
  /// The adaptive cell side: measures, and rebuilds when it pays.
  void check_cell_side();
  std::uint64_t cell_check_events() const {
    return std::max<std::uint64_t>(kCellCheckEvents, 64ull * sys.size());
  }
  void place_initial();
  void setup_observers();
  void predict_all();

  double clock_of(double t) const { return sampling.dt > 0.0 ? t : cycle_of(t); }
  double time_of_clock(double c) const {
    if (sampling.dt > 0.0) return c;
    return nu > 0.0 ? t_ref + (c - cyc_ref) / nu : kNever;
  }
  double cycle_of(double t) const { return cyc_ref + nu * (t - t_ref); }
  /// Looks per second of the look clock (the exact averages' unit).
  double looks_per_second() const {
    const double seconds =
        sampling.dt > 0.0 ? sampling.dt : (nu > 0.0 ? sampling.every_cycles / nu : kNever);
    return sampling.averages_per_sample / seconds;
  }
  double sample_interval() const { return sampling.dt > 0.0 ? sampling.dt : sampling.every_cycles; }
  void set_sample_clocks() {
    const double iv = sample_interval();
    next_sample_clock = (sample_k + 1) * iv;
    next_look_clock = sampling.averages_per_sample > 0
                          ? (look_k + 1) * iv / sampling.averages_per_sample
                          : kNever;
  }

  // --------------------------------------------------------- event loop
  /// Every candidate of disk i: crossings, walls, the 3 x 3 cells' disks,
  /// barriers, base.
  void predict(std::uint32_t i);
  /// After a cell crossing: the kept best pair, or all when it is stale.
  void predict_after_crossing(std::uint32_t i, EventKind crossing);
  /// crossing kNone: all; a crossing kind: the new row or column only.
  void predict_scan(std::uint32_t i, EventKind crossing);
  void scan_cells(std::uint32_t i, const Kinematics& k, double r, EventKind crossing,
                  BestPair& pair);
  // The parts of a prediction that need no other disk, for the disk in
  // (col, row) with state k at t_now and radius r; each keeps in `best` an
  // event earlier than the one it holds. predict_scan() and the check of a
  // loaded state (validate_loaded()) share them, so that the check holds a
  // file to the very rules the predictions follow.
  /// Crossings of its cell's boundaries, and the side and top walls.
  void consider_bounds(const Kinematics& k, double r, std::uint32_t col, std::uint32_t row,
                       Event& best) const;
  /// The barriers near its cell and the base (row 0), searched up to
  /// best.time as horizon.
  void consider_obstacles(const Kinematics& k, double r, std::uint32_t col, std::uint32_t row,
                          Event& best) const;
  void process(std::uint32_t i);
  bool on_disk_disk(std::uint32_t i, const Event& e);
  bool on_cell_crossing(std::uint32_t i, const Event& e);
  bool on_side_wall(std::uint32_t i, const Event& e);
  bool on_top_wall(std::uint32_t i, const Event& e);
  bool on_base(std::uint32_t i, const Event& e);
  bool on_barrier(std::uint32_t i, const Event& e);
  StopReason advance(double t_end, std::uint64_t max_events);
  void take_sample(double t);
  void apply_drive_change();
  double next_mean_crossing(double t) const;

  std::uint32_t cell_for(double x, double z) const {
    return grid.cell_index(grid.column_of(x), grid.row_of(z));
  }
  double energy_at(double t) const {
    double e = 0.0;
    for (std::uint32_t i = 0; i < sys.size(); ++i) {
      const Kinematics k = sys.state_at(i, t);
      e += sys.mass(i) * (0.5 * (k.vx * k.vx + k.vz * k.vz) + sys.g * k.z);
    }
    return e;
  }
  double kinetic_at(double t) const {
    double e = 0.0;
    for (std::uint32_t i = 0; i < sys.size(); ++i) e += sys.kinetic(i, t);
    return e;
  }
  /// GRAN_VALIDATE builds: check_invariants() now; abort with the list on a violation.
  void validate();

  EngineView view() const {
    EngineView v;
    v.sys = &sys;
    v.grid = &grid;
    v.queue = &queue;
    v.events = &ev;
    v.base = has_base ? &base : nullptr;
    v.barriers = &barriers;
    v.t_now = t_now;
    v.t_previous_check = t_prev_check;
    v.box_width = cfg.box.width;
    v.box_height = cfg.box.height;
    v.periodic_x = cfg.box.periodic_x;
    v.periodic_z = cfg.box.periodic_z;
    return v;
  }
  // simulation_state.cpp: the dynamic state, one list of fields.
  template <class Visitor>
  void visit_state(Visitor& v);
  void save(std::ostream& out) const;
  void load(std::istream& in);
  void validate_loaded() const;
  std::uint64_t hash() const;
};

// Inline here: predict_scan() calls them on every event, and the check of a
// loaded state in simulation_state.cpp calls them too.
inline void Simulation::Impl::consider_bounds(const Kinematics& k, double r, std::uint32_t col,
                                              std::uint32_t row, Event& best) const {
  const double g = sys.g;
  auto consider = [&](double dt, EventKind kind) {
    const double te = t_now + dt;
    if (te < best.time) {
      best.time = te;
      best.kind = kind;
      best.j = 0;
      best.counter = 0;
    }
  };
  // Cell crossings, each boundary moved out by the hysteresis cross_eps.
  if (k.vx > 0.0) {
    const double b = grid.right(col);
    if (b != INFINITY) consider(line_x(k.x, k.vx, b + cross_eps), EventKind::kCellRight);
  } else if (k.vx < 0.0) {
    const double b = grid.left(col);
    if (b != -INFINITY) consider(line_x(k.x, k.vx, b - cross_eps), EventKind::kCellLeft);
  }
  {
    const double top = grid.top(row);
    if (top != INFINITY) {
      consider(level_z(k.z, k.vz, g, top + cross_eps, +1), EventKind::kCellUp);
    }
    const double bot = grid.bottom(row);
    if (bot != -INFINITY) {
      consider(level_z(k.z, k.vz, g, bot - cross_eps, -1), EventKind::kCellDown);
    }
  }
  // Walls.
  if (!cfg.box.periodic_x) {
    if (col == 0 && k.vx < 0.0) consider(line_x(k.x, k.vx, r), EventKind::kWallLeft);
    if (col + 1 == grid.nx() && k.vx > 0.0) {
      consider(line_x(k.x, k.vx, cfg.box.width - r), EventKind::kWallRight);
    }
  }
  if (!cfg.box.periodic_z && grid.top(row) + cross_eps > cfg.box.height - r) {
    consider(level_z(k.z, k.vz, g, cfg.box.height - r, +1), EventKind::kWallTop);
  }
}

inline void Simulation::Impl::consider_obstacles(const Kinematics& k, double r, std::uint32_t col,
                                                 std::uint32_t row, Event& best) const {
  const double g = sys.g;
  // Barriers (cells near one only), with the best time so far as horizon.
  if (row < barrier_rows && col_bar_hi[col] > col_bar_lo[col]) {
    for (std::uint32_t b = col_bar_lo[col]; b < col_bar_hi[col]; ++b) {
      const BarrierHit hit =
          disk_barrier(k.x, k.z, k.vx, k.vz, g, r, barriers[b], best.time - t_now);
      if (hit.part != BarrierPart::kNone && t_now + hit.dt < best.time) {
        best.time = t_now + hit.dt;
        best.kind = EventKind::kBarrier;
        best.j = b;
        best.counter = 0;
        best.part = static_cast<std::uint8_t>(hit.part);
      }
    }
  }
  // Base (row 0 only).
  if (has_base && row == 0) {
    const BaseContact c = next_base_contact(k.z, k.vz, g, t_now, base, r, best.time);
    if (c.t < best.time) {
      best.time = std::max(c.t, t_now);
      best.kind = EventKind::kBase;
      best.j = 0;
      best.counter = 0;
      best.part = 0;
      best.base_velocity = c.vb;
    }
  }
}

}  // namespace gran
