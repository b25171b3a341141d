// The event-driven engine: the event loop behind core/edmd/simulation.h.
//
// ALGORITHM
// One event per disk (its earliest), in an indexed queue keyed by time with
// ties broken by disk index (core/edmd/event_queue.h). A disk's candidates are:
// its cell crossings (core/edmd/cell_grid.h), the side walls (edge columns only),
// the top wall (top rows only), the base (row 0 only), the barriers (cells
// near one only), and the disks of the 3 x 3 neighbour cells. Predictions
// are P's pure functions (core/edmd/predict.h, core/edmd/drive.h); what happens at an
// event is P's collision rules (core/edmd/collide.h). Lazy invalidation: a
// disk-disk event stores the partner's collision counter; when it comes up
// and the partner has moved on, the owner is re-predicted. Disks are
// advanced (their stored state moved to the current time) only when they
// take part in an event.
//
// ROBUSTNESS RULES
// - Never in the past: every predictor returns dt >= 0 and absolute times are
//   clamped to >= now; the clock never goes backwards.
// - Round-off overlaps: a pair found overlapping and approaching collides at
//   once (dt = 0); a pair found overlapping and separating is left alone
//   (it separates in a straight line). The same for walls, base and barrier.
// - Base restitution e < 1 would let a disk resting on a static base bounce
//   infinitely often in finite time (Zeno). Below a relative speed
//   v_elastic = sqrt(2 g 1e-6 sigma) (bounces lower than 1e-6 sigma) the base
//   collision is elastic, which bounds the events per cycle. With an elastic
//   base this rule never acts; with alpha(Vn) on the base, alpha -> 1 as
//   Vn -> 0 already, and the rule is the guard for the last 1e-6 sigma. A
//   moving base re-launches a resting disk at every cycle in any case.
// - Stall: if over `stall_window` popped queue entries (max(1e6, 200 N)) the
//   clock advanced less than 1e-12 s, the run throws StalledError (inelastic
//   collapse or a numerical trap) instead of hanging.
//
// DRIVE CHANGES
// set_drive() takes effect when the base next passes its mean height z = 0
// (triangle/sine: each half period; sawtooth: once per period while rising;
// none: at once), so its position stays continuous there (BaseMotion::retuned);
// the grid and all predictions are rebuilt then. set_restitution() takes
// effect at once (no prediction depends on r).
//
// The engine is split by concern: simulation_impl.h (the state), this file
// (set-up, prediction, one handler per event kind, the loop, the public
// face), initial_state.cpp (placement) and simulation_state.cpp (save, load,
// state_hash from one list of fields).
#include "core/edmd/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/edmd/collide.h"
#include "core/edmd/pair_scan.h"
#include "core/edmd/simulation_impl.h"
#include "core/edmd/state_io.h"
#include "core/util/format.h"

namespace gran {

// ------------------------------------------------------------------ set-up

void Simulation::Impl::init(const SimConfig& c, const SamplingDef& s) {
  cfg = c;
  sampling = s;
  std::vector<ConfigIssue> issues = cfg.validate();
  if (!(sampling.dt >= 0.0) || !std::isfinite(sampling.dt)) {
    issues.push_back(
        {"sampling.dt", shortest(sampling.dt), "a finite number >= 0 (0: use every_cycles)"});
  }
  if (sampling.dt == 0.0 && !(sampling.every_cycles > 0.0 && std::isfinite(sampling.every_cycles))) {
    issues.push_back(
        {"sampling.every_cycles", shortest(sampling.every_cycles), "a finite number > 0"});
  }
  if (sampling.dt == 0.0 && !(cfg.drive.frequency > 0.0)) {
    issues.push_back({"sampling.dt", "0",
                      "> 0 when drive.frequency is 0 (there are no cycles to sample on)"});
  }
  if (sampling.averages_per_sample < 0 || sampling.averages_per_sample > 100000) {
    issues.push_back({"sampling.averages_per_sample", std::to_string(sampling.averages_per_sample),
                      "an integer from 0 to 100000"});
  }
  if (!issues.empty()) throw ConfigError(issues);

  build_geometry();
  all_pairs_chosen = cfg.grid.cell_side == 0.0 && sys.size() <= kAllPairsDisks &&
                     !cfg.box.periodic_x && !cfg.box.periodic_z;
  build_grid();
  place_initial();
  setup_observers();
  obs.energy_initial = energy_at(0.0);
  obs.k_now = kinetic_at(0.0);
  if (sampling.averages == SamplingDef::Averages::kExact && sampling.averages_per_sample > 0) {
    obs.begin_exact(sys, 0.0, looks_per_second());
  }
  stall_window = std::max<std::uint64_t>(1000000, 200ull * sys.size());
  set_sample_clocks();
  predict_all();
}

void Simulation::Impl::build_geometry() {
  const std::uint32_t n = static_cast<std::uint32_t>(cfg.total_count());
  sys.resize(n);
  sys.g = cfg.gravity;
  sys.species_props.clear();
  r_max = 0.0;
  for (const SpeciesDef& sd : cfg.species) {
    sys.species_props.push_back({sd.mass, 0.5 * sd.diameter});
    r_max = std::max(r_max, 0.5 * sd.diameter);
  }
  cross_eps = kCellHysteresis * 2.0 * r_max;
  base = BaseMotion::from(cfg.drive);
  has_base = !cfg.box.periodic_z;
  nu = cfg.drive.frequency;
  v0 = cfg.cutoff_velocity();
  v_elastic_base = std::sqrt(2.0 * cfg.gravity * 1e-6 * cfg.mean_diameter());
  barriers.clear();
  for (int k = 1; k < cfg.compartments; ++k) {
    BarrierGeom b;
    b.x = cfg.box.width * k / cfg.compartments;
    b.height = cfg.barrier.height;
    b.thickness = cfg.barrier.thickness;
    barriers.push_back(b);
  }
  ev.assign(n, EventRecord{});
  ev_pair.assign(n, BestPair{});
}

void Simulation::Impl::build_grid() {
  // Cell side: at least the largest diameter; in dilute systems half the
  // mean spacing sqrt(area / N), which balances cell crossings against
  // neighbour scans (measured on panels4-C, docs/performance.md).
  const double lx = cfg.box.width, lz = cfg.box.height;
  // grid.cell_side, or the first guess that check_cell_side() then adapts
  // to the density the disks see.
  if (cfg.grid.cell_side > 0.0) cell_side = cfg.grid.cell_side;
  if (!(cell_side > 0.0)) {
    cell_side = kCellSpacingFactor * std::sqrt(lx * lz / std::max(1u, sys.size()));
  }
  const double s = std::max(2.0 * r_max * kCellSlack, cell_side);
  // Few disks in a closed box: no grid (all pairs, see simulation_impl.h),
  // one cell for the whole box, so no crossings at all: every disk's base
  // contact is predicted (as row 0's are) and every event is physical.
  const bool few = all_pairs_chosen;
  std::vector<ConfigIssue> issues;
  std::uint32_t nx = few ? 1 : std::max<std::uint32_t>(1, static_cast<std::uint32_t>(lx / s));
  nx = std::min<std::uint32_t>(nx, 1u << 15);
  if (cfg.box.periodic_x && nx < 3) {
    issues.push_back({"box.width", shortest(lx),
                      ">= 3 x the largest diameter (" + shortest(3 * s) + ") when periodic_x"});
  }
  const double cx = lx / nx;
  double z0 = 0.0, cz = 0.0;
  std::uint32_t nz = 1;
  if (cfg.box.periodic_z) {
    nz = std::max<std::uint32_t>(1, static_cast<std::uint32_t>(lz / s));
    if (nz < 3) {
      issues.push_back({"box.height", shortest(lz),
                        ">= 3 x the largest diameter (" + shortest(3 * s) + ") when periodic_z"});
    }
    nz = std::min<std::uint32_t>(nz, 1u << 15);
    cz = lz / nz;
  } else {
    // Row 0's top is the highest centre height at which a disk touches the base.
    const double zb = base.z_max() + r_max + 2.0 * cross_eps;
    const double span = lz - zb;
    const std::uint32_t rows_above =
        few        ? 0
        : span > s ? std::min<std::uint32_t>(static_cast<std::uint32_t>(span / s), 1u << 15)
                   : 0;
    nz = 1 + rows_above;
    cz = rows_above > 0 ? span / rows_above : s;
    z0 = zb - cz;
  }
  if (!issues.empty()) throw ConfigError(issues);
  grid.build(sys.size(), 0.0, cx, nx, cfg.box.periodic_x, z0, cz, nz, cfg.box.periodic_z);
  // One column and at most two rows (one cell for few disks; a fixed side
  // can give the base row and one above): every disk's 3 x 3 cells hold all
  // the others.
  all_pairs = nx == 1 && nz <= 2 && !cfg.box.periodic_x && !cfg.box.periodic_z;
  if (all_pairs) {
    traj.resize(sys.size());
  } else {
    traj.clear();
  }

  col_bar_lo.assign(nx, 0);
  col_bar_hi.assign(nx, 0);
  for (std::uint32_t c = 0; c < nx; ++c) {
    const double a = c * cx, b = (c + 1) * cx;
    bool any = false;
    for (std::uint32_t k = 0; k < barriers.size(); ++k) {
      const double half = 0.5 * barriers[k].thickness + r_max + 2.0 * cross_eps;
      if (barriers[k].x + half >= a && barriers[k].x - half <= b) {
        if (!any) col_bar_lo[c] = static_cast<std::uint16_t>(k);
        col_bar_hi[c] = static_cast<std::uint16_t>(k + 1);
        any = true;
      }
    }
  }
  barrier_rows = 0;
  if (!barriers.empty()) {
    for (std::uint32_t r = 0; r < nz; ++r) {
      if (grid.bottom(r) < cfg.barrier.height + r_max + 2.0 * cross_eps) barrier_rows = r + 1;
    }
  }
}

void Simulation::Impl::setup_observers() {
  ObserverLayout lay;
  lay.species = static_cast<std::uint32_t>(cfg.species.size());
  lay.compartments = static_cast<std::uint32_t>(cfg.compartments);
  lay.box_width = cfg.box.width;
  lay.box_height = cfg.box.height;
  const double sigma = cfg.mean_diameter();
  lay.z_lo = has_base ? base.z_min() : 0.0;
  lay.z_bin = sigma;
  lay.z_bins = std::max<std::uint32_t>(
      1, static_cast<std::uint32_t>(std::ceil((cfg.box.height - lay.z_lo) / sigma)));
  lay.z_bins = std::min<std::uint32_t>(lay.z_bins, 10000);
  lay.periodic_x = cfg.box.periodic_x;
  lay.periodic_z = cfg.box.periodic_z;
  if (lay.periodic_z) {  // bins that tile the period: an exact flight wraps onto them
    lay.z_bins = std::clamp<std::uint32_t>(
        static_cast<std::uint32_t>(std::lround(cfg.box.height / sigma)), 1, 10000);
    lay.z_bin = cfg.box.height / lay.z_bins;
  }
  double m_min = sys.species_props[0].mass;
  for (const SpeciesProps& p : sys.species_props) m_min = std::min(m_min, p.mass);
  const double v_thermal = std::sqrt(std::max(cfg.initial.temperature, 0.0) / m_min);
  lay.v_max = std::max({std::sqrt(2.0 * cfg.gravity * cfg.box.height), 8.0 * v_thermal,
                        8.0 * base.max_speed(), 1e-6});
  lay.pressure = cfg.box.periodic_x && cfg.box.periodic_z;
  obs.setup(lay);
  // Sized here for a state being loaded; begin_exact() starts them.
  if (sampling.averages == SamplingDef::Averages::kExact && sampling.averages_per_sample > 0) {
    obs.t_acc.assign(sys.size(), 0.0);
  }
}

void Simulation::Impl::predict_all() {
  refresh_all_trajectories();
  for (std::uint32_t i = 0; i < sys.size(); ++i) predict(i);
}

// -------------------------------------------------------------- predictions

void Simulation::Impl::predict(std::uint32_t i) { predict_scan(i, EventKind::kNone); }

void Simulation::Impl::predict_after_crossing(std::uint32_t i, EventKind crossing) {
  const BestPair& p = ev_pair[i];
  if (p.j == BestPair::kUnknown || (p.j != BestPair::kNone && sys.kin[p.j].counter != p.counter)) {
    predict(i);  // the best pair is stale or unknown: the next one is not known
  } else {
    predict_scan(i, crossing);
  }
}

// The pair tests through the cell lists: all 3 x 3 cells around disk i's,
// or after a crossing only the row or column of cells that came into reach
// (`pair` then holds the best pair of the cells left behind, still valid).
// A few candidates each (the adaptive cells hold 0.35 disks): disk_disk()
// on each; gathering them for the SIMD kernel was measured no faster here
// (docs/performance.md).
inline void Simulation::Impl::scan_cells(std::uint32_t i, const Kinematics& k_in, double r,
                                         EventKind crossing, BestPair& pair_out) {
  // Locals, not the references: a store to the pair could alias the disk's
  // state for the compiler, which then reloads it for every candidate (the
  // periodic gas ran 11 % slower so).
  const Kinematics k = k_in;
  BestPair pair = pair_out;
  const std::uint32_t cell = grid.cell_of(i);
  const std::uint32_t col = grid.column(cell), row = grid.row(cell);
  int dr_lo = -1, dr_hi = 1, dc_lo = -1, dc_hi = 1;
  // After a crossing, the best pair of the cells left behind stands.
  if (crossing != EventKind::kNone) pair = ev_pair[i];
  switch (crossing) {
    case EventKind::kCellRight: dc_lo = dc_hi = 1; break;
    case EventKind::kCellLeft: dc_lo = dc_hi = -1; break;
    case EventKind::kCellUp: dr_lo = dr_hi = 1; break;
    case EventKind::kCellDown: dr_lo = dr_hi = -1; break;
    default: break;
  }
  for (int dr = dr_lo; dr <= dr_hi; ++dr) {
    int rr = 0, wrap_z = 0;
    if (!grid.neighbour_row(row, dr, rr, wrap_z)) continue;
    const double shift_z = wrap_z * cfg.box.height;
    for (int dc = dc_lo; dc <= dc_hi; ++dc) {
      int cc = 0, wrap_x = 0;
      if (!grid.neighbour_column(col, dc, cc, wrap_x)) continue;
      const double shift_x = wrap_x * cfg.box.width;
      for (std::uint32_t j = grid.head(grid.cell_index(cc, rr)); j != CellGrid::kNone;
           j = grid.next(j)) {
        if (j == i) continue;
        const Kinematics o = sys.state_at(j, t_now);
        const double dt = disk_disk(o.x + shift_x - k.x, o.z + shift_z - k.z, o.vx - k.vx,
                                    o.vz - k.vz, r + sys.radius(j));
        const double te = t_now + dt;
        if (te < pair.time) pair = {te, j, sys.kin[j].counter};
      }
    }
  }
  pair_out = pair;
}

void Simulation::Impl::predict_scan(std::uint32_t i, EventKind crossing) {
  const Kinematics k = sys.state_at(i, t_now);
  const double r = sys.radius(i);
  const double g = sys.g;
  const std::uint32_t cell = grid.cell_of(i);
  const std::uint32_t col = grid.column(cell), row = grid.row(cell);
  Event best;
  consider_bounds(k, r, col, row, best);
  // Neighbours: all other disks when there is no grid to speak of, else
  // through the cell lists (periodic images by cell offset).
  BestPair pair;
  if (all_pairs) {
    refresh_trajectory(i);
    if (crossing == EventKind::kNone) {
      const TrajectoryArrays all{traj.x.data(), traj.z.data(), traj.vx.data(), traj.vz.data(),
                                 traj.t.data(), traj.r.data(), sys.size()};
      const EarliestContact e = earliest_contact_all(all, {k.x, k.z, k.vx, k.vz, r, i}, t_now, g);
      if (e.time < pair.time) {
        const auto j = static_cast<std::uint32_t>(e.k);
        pair = {e.time, j, sys.kin[j].counter};
      }
    } else {
      pair = ev_pair[i];  // every other disk was a candidate already
    }
  } else {
    scan_cells(i, k, r, crossing, pair);
  }
  ev_pair[i] = pair;
  if (pair.time < best.time) {
    best.time = pair.time;
    best.kind = EventKind::kDiskDisk;
    best.j = pair.j;
    best.counter = pair.counter;
  }
  consider_obstacles(k, r, col, row, best);
  ev[i] = EventRecord::of(best);
  queue.update(i, best.time);
}

// ----------------------------------------------------------------- events

// One handler per event kind; process() dispatches. A handler that returns
// true has re-predicted what it touched itself; else process() counts the
// event, bumps the disk's collision counter and re-predicts it.

inline bool Simulation::Impl::on_disk_disk(std::uint32_t i, const Event& e) {
  const double t = e.time;
  const std::uint32_t j = e.j;
  if (sys.kin[j].counter != e.counter) {  // stale: the partner moved on
    ++obs.stale;
    predict(i);
    return true;
  }
  obs.flight_end(sys, i, t);
  obs.flight_end(sys, j, t);
  sys.advance(i, t);
  sys.advance(j, t);
  Kinematics& a = sys.kin[i];
  Kinematics& b = sys.kin[j];
  double dx = b.x - a.x, dz = b.z - a.z;
  if (cfg.box.periodic_x) {
    const double h = 0.5 * cfg.box.width;
    if (dx > h) dx -= cfg.box.width; else if (dx < -h) dx += cfg.box.width;
  }
  if (cfg.box.periodic_z) {
    const double h = 0.5 * cfg.box.height;
    if (dz > h) dz -= cfg.box.height; else if (dz < -h) dz += cfg.box.height;
  }
  const double mi = sys.mass(i), mj = sys.mass(j);
  const double vix = a.vx, viz = a.vz;
  const double lost = collide_disks(cfg.restitution, v0, mi, mj, dx, dz, a.vx, a.vz, b.vx, b.vz);
  obs.flight_start(sys, i);
  obs.flight_start(sys, j);
  ++sys.kin[i].counter;
  ++sys.kin[j].counter;
  ++obs.event_counts[static_cast<int>(EventKind::kDiskDisk)];
  const double dpx = mi * (a.vx - vix), dpz = mi * (a.vz - viz);
  const double dp = std::sqrt(dpx * dpx + dpz * dpz);
  double cx = a.x + 0.5 * dx;
  if (cfg.box.periodic_x) cx -= cfg.box.width * std::floor(cx / cfg.box.width);
  obs.on_disk_disk(obs.compartment_of(cx), sys.kin[i].species, sys.kin[j].species, lost,
                   sys.radius(i) + sys.radius(j), dp);
  if (obs.lay.pressure) obs.on_kinetic_change(t, -lost);
  refresh_trajectory(j);  // i's prediction tests j's new trajectory
  predict(i);
  predict(j);
  return true;
}

inline bool Simulation::Impl::on_cell_crossing(std::uint32_t i, const Event& e) {
  const std::uint32_t cell = grid.cell_of(i);
  int col = static_cast<int>(grid.column(cell)), row = static_cast<int>(grid.row(cell));
  Kinematics& k = sys.kin[i];
  switch (e.kind) {
    case EventKind::kCellLeft:
      if (--col < 0) {
        col += grid.nx();
        k.x += cfg.box.width;
      }
      break;
    case EventKind::kCellRight:
      if (++col >= static_cast<int>(grid.nx())) {
        col -= grid.nx();
        k.x -= cfg.box.width;
      }
      break;
    case EventKind::kCellDown:
      if (--row < 0) {
        row += grid.nz();
        k.z += cfg.box.height;
      }
      break;
    default:
      if (++row >= static_cast<int>(grid.nz())) {
        row -= grid.nz();
        k.z -= cfg.box.height;
      }
      break;
  }
  grid.move(i, grid.cell_index(col, row));
  ++obs.event_counts[static_cast<int>(e.kind)];
  predict_after_crossing(i, e.kind);
  return true;
}

inline bool Simulation::Impl::on_side_wall(std::uint32_t i, const Event& e) {
  const double t = e.time;
  obs.flight_end(sys, i, t);
  sys.advance(i, t);
  Kinematics& k = sys.kin[i];
  obs.dp_left += e.kind == EventKind::kWallLeft ? 2.0 * sys.mass(i) * std::fabs(k.vx) : 0.0;
  obs.dp_right += e.kind == EventKind::kWallRight ? 2.0 * sys.mass(i) * std::fabs(k.vx) : 0.0;
  reflect_wall(k.vx);
  obs.flight_start(sys, i);
  return false;
}

inline bool Simulation::Impl::on_top_wall(std::uint32_t i, const Event& e) {
  const double t = e.time;
  obs.flight_end(sys, i, t);
  sys.advance(i, t);
  Kinematics& k = sys.kin[i];
  obs.dp_top += 2.0 * sys.mass(i) * std::fabs(k.vz);
  reflect_wall(k.vz);
  obs.flight_start(sys, i);
  return false;
}

inline bool Simulation::Impl::on_base(std::uint32_t i, const Event& e) {
  const double t = e.time;
  obs.flight_end(sys, i, t);
  sys.advance(i, t);
  Kinematics& k = sys.kin[i];
  const double vb = e.base_velocity;
  const double rel = std::fabs(k.vz - vb);
  const double e_base =
      rel < v_elastic_base ? 1.0 : base_restitution(cfg.restitution, rel, v0);
  const double vz_old = k.vz;
  const BaseEnergy be = collide_base(sys.mass(i), vb, e_base, k.vz);
  obs.on_base(be.injected, be.dissipated, sys.mass(i) * std::fabs(k.vz - vz_old));
  if (obs.lay.pressure) obs.on_kinetic_change(t, be.injected - be.dissipated);
  obs.flight_start(sys, i);
  return false;
}

inline bool Simulation::Impl::on_barrier(std::uint32_t i, const Event& e) {
  const double t = e.time;
  obs.flight_end(sys, i, t);
  sys.advance(i, t);
  Kinematics& k = sys.kin[i];
  collide_barrier(barriers[e.j], static_cast<BarrierPart>(e.part), k.x, k.z, k.vx, k.vz);
  obs.flight_start(sys, i);
  return false;
}

void Simulation::Impl::process(std::uint32_t i) {
  const Event e = ev[i].at(queue.time_of(i));
  t_now = e.time;
  bool done = false;
  switch (e.kind) {
    case EventKind::kDiskDisk: done = on_disk_disk(i, e); break;
    case EventKind::kCellLeft:
    case EventKind::kCellRight:
    case EventKind::kCellDown:
    case EventKind::kCellUp: done = on_cell_crossing(i, e); break;
    case EventKind::kWallLeft:
    case EventKind::kWallRight: done = on_side_wall(i, e); break;
    case EventKind::kWallTop: done = on_top_wall(i, e); break;
    case EventKind::kBase: done = on_base(i, e); break;
    case EventKind::kBarrier: done = on_barrier(i, e); break;
    case EventKind::kNone:
    case EventKind::kCount: return;  // never scheduled
  }
  if (done) return;
  ++sys.kin[i].counter;
  ++obs.event_counts[static_cast<int>(e.kind)];
  predict(i);
}

double Simulation::Impl::next_mean_crossing(double t) const {
  if (base.waveform == Waveform::kNone || !(base.frequency > 0.0)) return t;
  // Phases where the base passes its mean height continuously: triangle and
  // sine at every half period, sawtooth at integers (its drop jumps over it).
  const double p = base.phase(t);
  const double step = base.waveform == Waveform::kSawtooth ? 1.0 : 0.5;
  double target = std::ceil(p / step) * step;
  double tc = base.t0 + (target - base.phase0) / base.frequency;
  if (tc < t) {
    target += step;
    tc = base.t0 + (target - base.phase0) / base.frequency;
  }
  return tc;
}

void Simulation::Impl::apply_drive_change() {
  const double t = t_change;
  t_now = t;
  const double cyc = cycle_of(t);
  cfg.drive.amplitude = pending_amplitude;
  cfg.drive.frequency = pending_frequency;
  if (base.waveform != Waveform::kNone) {
    base = base.retuned(t, cfg.drive.effective_amplitude(), pending_frequency);
  }
  cyc_ref = cyc;
  t_ref = t;
  nu = pending_frequency;
  obs.set_weight(sys, t, looks_per_second());
  pending_drive = false;
  t_change = kNever;
  // Rebuild the grid (row 0 depends on the stroke) and every prediction.
  rebuild_grid();
}

void Simulation::Impl::rebuild_grid() {
  for (std::uint32_t i = 0; i < sys.size(); ++i) sys.advance(i, t_now);
  build_grid();
  for (std::uint32_t i = 0; i < sys.size(); ++i) {
    grid.insert(i, cell_for(sys.kin[i].x, sys.kin[i].z));
  }
  predict_all();
}

void Simulation::Impl::check_cell_side() {
  const std::uint32_t n = sys.size();
  if (n < 2 || cfg.grid.cell_side > 0.0) return;  // a fixed side was asked for
  if (all_pairs_chosen) return;                   // no grid to adapt
  // The density a disk sees: the other disks in the 3 x 3 cells around its
  // own, per unit area of those cells. A single cell would not do: a cell
  // about one diameter wide holds at most one centre in a dense gas (the
  // disks exclude each other), so its cellmates read as a near-vacuum and
  // the side grew, then shrank again, at every check.
  const std::uint32_t nx = grid.nx(), nz = grid.nz();
  std::vector<std::uint32_t> k(static_cast<std::size_t>(nx) * nz, 0);
  for (std::uint32_t row = 0; row < nz; ++row)
    for (std::uint32_t col = 0; col < nx; ++col)
      for (std::uint32_t j = grid.head(grid.cell_index(col, row)); j != CellGrid::kNone;
           j = grid.next(j))
        ++k[static_cast<std::size_t>(row) * nx + col];
  double seen = 0.0;  // sum over disks of (others in the block) / (block area)
  const double cell_area = grid.cx() * grid.cz();
  for (std::uint32_t row = 0; row < nz; ++row) {
    for (std::uint32_t col = 0; col < nx; ++col) {
      const std::uint32_t own = k[static_cast<std::size_t>(row) * nx + col];
      if (own == 0) continue;
      double block = 0.0, cells = 0.0;
      grid.for_each_neighbour_cell(col, row, [&](std::uint32_t cc, std::uint32_t rr, int, int) {
        block += k[static_cast<std::size_t>(rr) * nx + cc];
        cells += 1.0;
      });
      seen += own * (block - 1.0) / (cells * cell_area);
    }
  }
  const double s_min = 2.0 * r_max * kCellSlack;
  const double s_now = std::max(s_min, cell_side);
  const double rho = seen / n;
  double s_new = rho > 0.0 ? std::sqrt(kCellTargetMates / rho) : 2.0 * s_now;
  s_new = std::clamp(s_new, 0.5 * s_now, 2.0 * s_now);
  s_new = std::max(s_min, std::min(s_new, cfg.max_cell_side()));
  if (s_new > s_now * kCellChangeRatio || s_new * kCellChangeRatio < s_now) {
    cell_side = s_new;
    rebuild_grid();
  }
}

void Simulation::Impl::take_sample(double t) {
  OccupationSample s;
  s.t = t;
  s.cycle = cycle_of(t);
  s.events = n_events;
  const std::size_t k = cfg.compartments, ns = cfg.species.size();
  s.counts.assign(k, std::vector<int>(ns, 0));
  s.kinetic.assign(k, std::vector<double>(ns, 0.0));
  for (std::uint32_t i = 0; i < sys.size(); ++i) {
    const Kinematics q = sys.state_at(i, t);
    const double m = sys.mass(i);
    const double ke = 0.5 * m * (q.vx * q.vx + q.vz * q.vz);
    const std::uint32_t c = obs.compartment_of(q.x);
    s.counts[c][sys.kin[i].species] += 1;
    s.kinetic[c][sys.kin[i].species] += ke;
    s.kinetic_total += ke;
    s.potential_total += m * sys.g * q.z;
  }
  samples.push_back(std::move(s));
  obs.sync_com(sys, t);
}

StopReason Simulation::Impl::advance(double t_end, std::uint64_t max_events) {
  std::uint64_t done = 0;
  // The next sample, look or drive change, recomputed only when one of them
  // happens (two divisions per event otherwise); the next grid check as an
  // event number (a 64-bit modulo per event otherwise).
  auto next_global = [this] {
    return std::min({time_of_clock(next_sample_clock), time_of_clock(next_look_clock), t_change});
  };
  double t_glob = next_global();
  const std::uint64_t check_every = cell_check_events();
  std::uint64_t next_check = (n_events / check_every + 1) * check_every;
  for (;;) {
    const double t_ev = queue.top_time();
    if (t_glob <= t_ev && t_glob <= t_end) {
      const double t_sample = time_of_clock(next_sample_clock);
      const double tg = std::max(t_glob, t_now);
      if (t_glob == t_change) {
        apply_drive_change();
      } else if (t_glob == t_sample) {
        t_now = tg;
        take_sample(tg);
        // Sampled by cycles: the sample's cycle is the clock's multiple of
        // every_cycles itself (3000, not 3000.0000029999997 recomputed from t).
        if (sampling.dt == 0.0) samples.back().cycle = next_sample_clock;
        ++sample_k;
        set_sample_clocks();
      } else {
        t_now = tg;
        obs.tick(sys, tg);
        ++look_k;
        set_sample_clocks();
      }
      t_glob = next_global();
      continue;
    }
    if (t_ev > t_end) {
      if (t_end == kNever) {
        throw StalledError("nothing can ever happen: no event is scheduled (all disks at rest "
                           "without gravity?) and no end time was given");
      }
      if (t_end > t_now) t_now = t_end;
      return StopReason::kTimeReached;
    }
    if (done >= max_events) return StopReason::kEventBudget;
    const std::uint32_t i = queue.top();
    const std::uint64_t stale_before = obs.stale;
    process(i);
    if (obs.stale == stale_before) {
      ++n_events;
      ++done;
      if (n_events == next_check) {
        check_cell_side();
        next_check += check_every;
      }
#ifdef GRAN_VALIDATE_EVERY
      if (n_events % GRAN_VALIDATE_EVERY == 0) validate();
#endif
    }
    if (++stall_count >= stall_window) {
      if (t_now - stall_t < 1e-12) {
        std::ostringstream m;
        m.precision(17);
        m << "simulation stalled: simulated time advanced only " << (t_now - stall_t)
          << " s over the last " << stall_count << " events (t = " << t_now
          << " s, " << n_events << " events in all): inelastic collapse or a numerical trap";
        throw StalledError(m.str());
      }
      stall_count = 0;
      stall_t = t_now;
    }
  }
}

// ------------------------------------------------------------ public face

Simulation::Simulation(const SimConfig& config, SamplingDef sampling)
    : impl_(std::make_unique<Impl>()) {
  impl_->queue.reset(static_cast<std::uint32_t>(std::max(config.total_count(), 0)));
  impl_->init(config, sampling);
}
Simulation::Simulation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

const SimConfig& Simulation::config() const { return impl_->cfg; }
double Simulation::time() const { return impl_->t_now; }
double Simulation::cycle() const { return impl_->cycle_of(impl_->t_now); }
std::uint64_t Simulation::events() const { return impl_->n_events; }

StopReason Simulation::advance(double t_end, std::uint64_t max_events) {
  return impl_->advance(t_end, max_events);
}

std::vector<OccupationSample> Simulation::take_samples() {
  std::vector<OccupationSample> out;
  out.swap(impl_->samples);
  return out;
}

void Simulation::set_drive(double amplitude, double frequency) {
  Impl& m = *impl_;
  SimConfig trial = m.cfg;
  trial.drive.amplitude = amplitude;
  trial.drive.frequency = frequency;
  std::vector<ConfigIssue> issues;
  for (const ConfigIssue& i : trial.validate()) {
    if (i.field.rfind("drive.", 0) == 0 || i.field == "box.height") issues.push_back(i);
  }
  if (m.sampling.dt == 0.0 && !(frequency > 0.0)) {
    issues.push_back({"drive.frequency", shortest(frequency), "> 0 while sampling by cycles"});
  }
  if (!issues.empty()) throw ConfigError(issues);
  m.pending_drive = true;
  m.pending_amplitude = amplitude;
  m.pending_frequency = frequency;
  m.t_change = m.next_mean_crossing(m.t_now);
}

void Simulation::set_restitution(double r) {
  if (!(r > 0.0 && r <= 1.0)) {
    throw ConfigError({{"restitution.r", shortest(r), "a number in (0, 1]"}});
  }
  impl_->cfg.restitution.r = r;
}

Snapshot Simulation::snapshot() const {
  const Impl& m = *impl_;
  Snapshot s;
  s.t = m.t_now;
  s.cycle = cycle();
  s.box_width = m.cfg.box.width;
  s.box_height = m.cfg.box.height;
  s.base_z = m.has_base ? m.base.z(m.t_now) : 0.0;
  for (const BarrierGeom& b : m.barriers) s.barriers.push_back({b.x, b.height, b.thickness});
  for (const SpeciesDef& sd : m.cfg.species) {
    s.species_names.push_back(sd.name);
    s.species_masses.push_back(sd.mass);
  }
  s.periodic_x = m.cfg.box.periodic_x;
  s.periodic_z = m.cfg.box.periodic_z;
  s.disks.reserve(m.sys.size());
  for (std::uint32_t i = 0; i < m.sys.size(); ++i) {
    const Kinematics k = m.sys.state_at(i, m.t_now);
    double x = k.x, z = k.z;
    if (m.cfg.box.periodic_x) x -= m.cfg.box.width * std::floor(x / m.cfg.box.width);
    if (m.cfg.box.periodic_z) z -= m.cfg.box.height * std::floor(z / m.cfg.box.height);
    s.disks.push_back({x, z, m.sys.radius(i), m.sys.kin[i].species, k.vx, k.vz});
  }
  return s;
}

WindowTally Simulation::take_window() { return impl_->obs.take_window(impl_->sys, impl_->t_now); }

Observables Simulation::observables() const {
  return impl_->obs.result(impl_->sys, impl_->t_now, impl_->energy_at(impl_->t_now));
}

double Simulation::cell_side() const {
  return std::max(2.0 * impl_->r_max * kCellSlack, impl_->cell_side);
}

double Simulation::total_energy() const { return impl_->energy_at(impl_->t_now); }

void Simulation::momentum(double& px, double& pz) const {
  px = pz = 0.0;
  for (std::uint32_t i = 0; i < impl_->sys.size(); ++i) {
    const Kinematics k = impl_->sys.state_at(i, impl_->t_now);
    px += impl_->sys.mass(i) * k.vx;
    pz += impl_->sys.mass(i) * k.vz;
  }
}

std::size_t Simulation::memory_bytes() const {
  const Impl& m = *impl_;
  const Observers& o = m.obs;
  const std::size_t obs_bytes =
      sizeof(double) * (o.ke_species.capacity() + o.n_species.capacity() + o.prof_n.capacity() +
                        o.prof_ke.capacity() + o.hist_vx.capacity() + o.hist_vz.capacity() +
                        o.hist_v_out.capacity() + o.hist_com.capacity() + o.t_acc.capacity()) +
      sizeof(std::uint64_t) * o.collisions.capacity();
  return sizeof(Impl) + m.sys.memory_bytes() + m.grid.memory_bytes() + m.queue.memory_bytes() +
         m.ev.capacity() * sizeof(EventRecord) + m.ev_pair.capacity() * sizeof(Impl::BestPair) +
         m.col_bar_lo.capacity() * 4 + m.traj.memory_bytes() + obs_bytes;
}

// A GRAN_VALIDATE build calls this inside the loop: a violation is our bug
// (states and configs are checked when they come in), so it aborts with the
// list, as an assert would, rather than throw into a catch-all that a
// session or a sweep turns into an ordinary error.
void Simulation::Impl::validate() {
  // Its own clock of the last check: t_prev_check is part of the state (and
  // of state_hash), and a validation build must follow the same bits.
  EngineView v = view();
  v.t_previous_check = t_validated;
  std::vector<std::string> problems = gran::check_invariants(v);
  for (std::string& p : trajectory_copy_problems()) problems.push_back(std::move(p));
  t_validated = t_now;
  if (problems.empty()) return;
  std::fprintf(stderr, "GRAN_VALIDATE: invariants broken after event %llu (t = %.17g s):\n",
               static_cast<unsigned long long>(n_events), t_now);
  for (const std::string& p : problems) std::fprintf(stderr, "  %s\n", p.c_str());
  std::abort();
}

std::vector<std::string> Simulation::Impl::trajectory_copy_problems() const {
  std::vector<std::string> out;
  if (!all_pairs) return out;
  if (traj.x.size() != padded_size(sys.size())) {
    return {"the all-pairs copy holds the wrong number of disks"};
  }
  for (std::uint32_t i = 0; i < sys.size() && out.size() < 4; ++i) {
    const Kinematics& k = sys.kin[i];
    if (traj.x[i] != k.x || traj.z[i] != k.z || traj.vx[i] != k.vx || traj.vz[i] != k.vz ||
        traj.t[i] != k.t || traj.r[i] != sys.radius(i)) {
      out.push_back("disk " + std::to_string(i) + ": the all-pairs copy differs from its record");
    }
  }
  return out;
}

std::vector<std::string> Simulation::check_invariants() const {
  std::vector<std::string> out = gran::check_invariants(impl_->view());
  for (std::string& p : impl_->trajectory_copy_problems()) out.push_back(std::move(p));
  impl_->t_prev_check = impl_->t_now;
  return out;
}

void Simulation::save(std::ostream& out) const { impl_->save(out); }

Simulation Simulation::load(std::istream& in) {
  auto impl = std::make_unique<Impl>();
  impl->load(in);
  // What the engine could not have written is refused whole: the field
  // checks of the load admit a disk one cell from its own (the crossing
  // hysteresis), the invariants hold it to its cell (the state fuzzer found
  // a disk 1.1 cm outside its row that loaded). The free function: the
  // loaded state, its hash included, stays as it was read.
  if (const std::vector<std::string> broken = gran::check_invariants(impl->view());
      !broken.empty()) {
    throw StateError("state file: the engine's invariants do not hold: " + broken.front());
  }
  return Simulation(std::move(impl));
}

}  // namespace gran
