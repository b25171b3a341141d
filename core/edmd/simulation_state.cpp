// Save, load and state_hash of the engine (Simulation::Impl), from one list
// of fields: visit_state() walks the dynamic state in file order, and three
// visitors write it (save), read it back (load) and hash it (state_hash). A
// field added to the list is saved, loaded and hashed alike; a field that
// load reads and drops changes the hash of the loaded run, which the
// determinism tests (tests/edmd/state_io_test.cpp) compare.
//
// What is not in the list is rebuilt from the config: the geometry, the
// grid's shape, the queue (from the checked events), the observers' layout.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <type_traits>

#include "core/edmd/simulation_impl.h"
#include "core/edmd/state_io.h"
#include "core/util/format.h"

namespace gran {

namespace {

// 2: the config gained restitution.base_law and drive.scale; 3: the
// observers' v_x blocks; 4: the grid's adaptive cell side (1 to 3 still
// read: without blocks, the cell side of the first guess); 5: each disk's
// best pair kept across cell crossings (before: not known, a full scan at
// the next crossing); 6: the observers' profile passages and windows
// (Simulation::take_window; before: none taken, no passages counted); 7: the
// event counts by kind name (before: the eleven kinds of then, by position),
// so that a new event kind keeps every saved state readable; 8: whether
// the grid is "all pairs" (no grid to speak of for few disks; before: never,
// the cells of the saved side, which a state keeps when it loads).
constexpr int kStateVersion = 8;

/// Writes each field to the state file.
struct Saving {
  static constexpr bool kLoading = false;
  StateWriter& w;
  void key(const char* name) { w.key(name); }
  void line() { w.line(); }
  void f64(double& v) { w.f64(v); }
  template <class T>
  void u64(T& v) {
    w.u64(static_cast<std::uint64_t>(v));
  }
  template <class T>
  void i64(T& v) {
    w.i64(static_cast<std::int64_t>(v));
  }
  void flag(bool& v) { w.i64(v ? 1 : 0); }
  void observers(Observers& o) { write_observers(w, o); }
  int version() const { return kStateVersion; }
};

/// Reads each field back, in the same order.
struct Loading {
  static constexpr bool kLoading = true;
  StateReader& r;
  void key(const char* name) { r.key(name); }
  void line() {}
  void f64(double& v) { v = r.f64(); }
  template <class T>
  void u64(T& v) {
    v = static_cast<T>(r.u64());
  }
  template <class T>
  void i64(T& v) {
    v = static_cast<T>(r.i64());
  }
  void flag(bool& v) { v = r.i64() != 0; }
  void observers(Observers& o) { read_observers(r, o); }
  int version() const { return r.version(); }
};

/// FNV-1a over each field's value (the observers through their file text).
struct Hashing {
  static constexpr bool kLoading = false;
  std::uint64_t h = 1469598103934665603ull;
  void mix(const void* p, std::size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (std::size_t q = 0; q < n; ++q) {
      h ^= c[q];
      h *= 1099511628211ull;
    }
  }
  void key(const char*) {}
  void line() {}
  void f64(double& v) { mix(&v, sizeof v); }
  template <class T>
  void u64(T& v) {
    const std::uint64_t x = static_cast<std::uint64_t>(v);
    mix(&x, sizeof x);
  }
  template <class T>
  void i64(T& v) {
    const std::int64_t x = static_cast<std::int64_t>(v);
    mix(&x, sizeof x);
  }
  void flag(bool& v) {
    const std::int64_t x = v ? 1 : 0;
    mix(&x, sizeof x);
  }
  void observers(Observers& o) {
    std::ostringstream text;
    StateWriter w(text);
    write_observers(w, o);
    const std::string s = text.str();
    mix(s.data(), s.size());
  }
  int version() const { return kStateVersion; }
};

}  // namespace

template <class Visitor>
void Simulation::Impl::visit_state(Visitor& v) {
  v.key("clock");
  v.f64(t_now);
  v.u64(n_events);
  v.f64(t_prev_check);
  v.f64(cyc_ref);
  v.f64(t_ref);
  v.f64(nu);
  v.key("drive");
  v.i64(base.waveform);
  v.f64(base.amplitude);
  v.f64(base.frequency);
  v.f64(base.phase0);
  v.f64(base.t0);
  v.f64(base.offset);
  v.flag(pending_drive);
  v.f64(pending_amplitude);
  v.f64(pending_frequency);
  v.f64(t_change);
  v.key("sampling_clock");
  v.f64(next_sample_clock);
  v.f64(next_look_clock);
  v.u64(sample_k);
  v.u64(look_k);
  v.key("stall");
  v.u64(stall_count);
  v.f64(stall_t);
  if (v.version() >= 4) {
    v.key("grid");
    v.f64(cell_side);
  }
  if (v.version() >= 8) {
    v.flag(all_pairs_chosen);
  } else if constexpr (Visitor::kLoading) {
    all_pairs_chosen = false;  // saved on cells: it goes on with them
  }
  if constexpr (Visitor::kLoading) {
    stall_window = std::max<std::uint64_t>(1000000, 200ull * sys.size());
    // 0 (a file before version 4): build_grid's first guess, as then.
    if (!(std::isfinite(cell_side) && cell_side >= 0.0 &&
          cell_side <= std::max(cfg.box.width, cfg.box.height))) {
      throw StateError("state file: grid cell side " + shortest(cell_side) +
                       " is not in [0, the box's larger side]");
    }
    build_grid();
  }

  v.key("disks");
  std::uint64_t n = sys.size();
  v.u64(n);
  if constexpr (Visitor::kLoading) {
    if (n != sys.size()) {
      throw StateError("disk count " + std::to_string(n) + " differs from the config's");
    }
    queue.reset(static_cast<std::uint32_t>(n));
    loaded_time.assign(n, kNever);
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    Kinematics& k = sys.kin[i];
    v.line();
    v.u64(sys.kin[i].species);
    v.f64(k.x);
    v.f64(k.z);
    v.f64(k.vx);
    v.f64(k.vz);
    v.f64(k.t);
    v.u64(sys.kin[i].counter);
    std::uint64_t cell = Visitor::kLoading ? 0 : grid.cell_of(i);
    v.u64(cell);
    if constexpr (Visitor::kLoading) {
      if (cell >= grid.cell_count() ||
          grid.column(static_cast<std::uint32_t>(cell)) >= grid.nx() ||
          grid.row(static_cast<std::uint32_t>(cell)) >= grid.nz()) {
        throw StateError("state file: bad cell index " + std::to_string(cell));
      }
      grid.insert(i, static_cast<std::uint32_t>(cell));
    }
    // The event with its time (the queue's key) and, as before the record
    // kept it in the partner's bits, a base velocity (0 unless a base contact).
    Event e;
    if constexpr (!Visitor::kLoading) e = ev[i].at(queue.time_of(i));
    v.f64(e.time);
    v.u64(e.j);
    v.u64(e.counter);
    v.u64(e.kind);
    v.u64(e.part);
    v.f64(e.base_velocity);
    if constexpr (Visitor::kLoading) {
      if (e.kind == EventKind::kBase) e.j = e.counter = 0;
      ev[i] = EventRecord::of(e);
      loaded_time[i] = e.time;
    }
    BestPair& p = ev_pair[i];
    if (v.version() >= 5) {
      v.f64(p.time);
      v.u64(p.j);
      v.u64(p.counter);
    } else if constexpr (Visitor::kLoading) {
      p = BestPair{};
      p.j = BestPair::kUnknown;
    }
  }
  if constexpr (Visitor::kLoading) {
    validate_loaded();
    refresh_all_trajectories();
    for (std::uint32_t i = 0; i < n; ++i) queue.update(i, loaded_time[i]);
    loaded_time = {};
    setup_observers();
  }
  v.observers(obs);
  if constexpr (Visitor::kLoading) {
    // The exact averages' per-disk times: one per disk, inside [0, t].
    if (obs.exact != (sampling.averages == SamplingDef::Averages::kExact &&
                      sampling.averages_per_sample > 0) ||
        (obs.exact && obs.t_acc.size() != n) || (!obs.exact && !obs.t_acc.empty())) {
      throw StateError("state file: the exact averages do not match the sampling or the disks");
    }
    for (double ta : obs.t_acc) {
      if (!(std::isfinite(ta) && ta >= 0.0 && ta <= t_now)) {
        throw StateError("state file: an exact-average time " + shortest(ta) + " outside [0, t]");
      }
    }
    if (obs.exact && !(obs.com_t <= t_now && obs.weight_since <= t_now)) {
      throw StateError("state file: exact averages ahead of the clock");
    }
    if (obs.window_t0 > t_now) {
      throw StateError("state file: the open window starts after the clock");
    }
  }

  v.key("samples");
  std::uint64_t ns = samples.size();
  v.u64(ns);
  // Grown one sample at a time when loading: a hostile count fails at the
  // first sample missing from the file, not at an allocation of its size.
  if constexpr (Visitor::kLoading) samples.clear();
  for (std::uint64_t q = 0; q < ns; ++q) {
    if constexpr (Visitor::kLoading) samples.emplace_back();
    OccupationSample& sm = Visitor::kLoading ? samples.back() : samples[q];
    v.line();
    v.f64(sm.t);
    v.f64(sm.cycle);
    v.u64(sm.events);
    v.f64(sm.kinetic_total);
    v.f64(sm.potential_total);
    if constexpr (Visitor::kLoading) {
      sm.counts.assign(cfg.compartments, std::vector<int>(cfg.species.size()));
      sm.kinetic.assign(cfg.compartments, std::vector<double>(cfg.species.size()));
    }
    std::int64_t total = 0;
    for (std::size_t c = 0; c < sm.counts.size(); ++c) {
      for (std::size_t a = 0; a < sm.counts[c].size(); ++a) {
        std::int64_t count = sm.counts[c][a];
        v.i64(count);
        if constexpr (Visitor::kLoading) {
          if (count < 0 || count > static_cast<std::int64_t>(sys.size())) {
            throw StateError("state file: sample " + std::to_string(q) + " counts " +
                             std::to_string(count) + " disks in one compartment");
          }
          sm.counts[c][a] = static_cast<int>(count);
        }
        total += count;
        v.f64(sm.kinetic[c][a]);
      }
    }
    if constexpr (Visitor::kLoading) {
      if (total != static_cast<std::int64_t>(sys.size()) || !std::isfinite(sm.t) ||
          !std::isfinite(sm.cycle)) {
        throw StateError("state file: sample " + std::to_string(q) + " holds " +
                         std::to_string(total) + " disks of " + std::to_string(sys.size()) +
                         " or a time that is not finite");
      }
    }
  }
}

// The visitors that only read the state walk it through a const_cast:
// Saving and Hashing never write to a field.
void Simulation::Impl::save(std::ostream& out) const {
  StateWriter w(out);
  w.begin("gransim-state", kStateVersion);
  write_config(w, cfg);
  w.key("sampling");
  w.f64(sampling.every_cycles);
  w.f64(sampling.dt);
  w.i64(sampling.averages_per_sample);
  w.i64(sampling.averages == SamplingDef::Averages::kLooks ? 1 : 0);
  Saving saving{w};
  const_cast<Impl*>(this)->visit_state(saving);
  w.end();
}

void Simulation::Impl::load(std::istream& in) {
  StateReader r(in);
  r.begin("gransim-state", 1, kStateVersion);
  SimConfig c = read_config(r);
  SamplingDef s;
  r.key("sampling");
  s.every_cycles = r.f64();
  s.dt = r.f64();
  s.averages_per_sample = static_cast<int>(r.i64());
  // Before version 5 every run took looks.
  s.averages = r.version() < 5 || r.i64() != 0 ? SamplingDef::Averages::kLooks
                                                : SamplingDef::Averages::kExact;
  // Rebuild the static parts from the config, then overwrite every state.
  cfg = c;
  sampling = s;
  {
    std::vector<ConfigIssue> issues = cfg.validate();
    if (!issues.empty()) throw ConfigError(issues);
  }
  build_geometry();
  Loading loading{r};
  visit_state(loading);
  r.end();
}

std::uint64_t Simulation::Impl::hash() const {
  Hashing hashing;
  const_cast<Impl*>(this)->visit_state(hashing);
  return hashing.h;
}

// A state file is input, not trusted memory: every index, count and time it
// gives is checked before the engine uses it (a species or partner index out
// of range would read past arrays; a NaN position or a -inf event time would
// make advance() loop for ever). The grid cells must hold the positions (the
// saved cell may differ from cell_for() only by the crossing hysteresis, i.e.
// be a neighbour); the queue is rebuilt from the checked events.
void Simulation::Impl::validate_loaded() const {
  auto bad = [](const std::string& what) { throw StateError("state file: " + what); };
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(t_now) || t_now < 0.0) bad("clock t = " + shortest(t_now) + ", not a time >= 0");
  for (double v : {cyc_ref, t_ref, nu, base.amplitude, base.frequency, base.phase0, base.t0,
                   base.offset, pending_amplitude, pending_frequency, stall_t}) {
    if (!finite(v)) bad("a drive or clock value is " + shortest(v));
  }
  if (base.amplitude < 0.0 || base.frequency < 0.0) bad("negative drive amplitude or frequency");
  if (static_cast<int>(base.waveform) < 0 || static_cast<int>(base.waveform) > 3) {
    bad("waveform " + std::to_string(static_cast<int>(base.waveform)));
  }
  for (double v : {t_change, next_sample_clock, next_look_clock}) {
    if (!(v == kNever || (finite(v) && v >= 0.0))) bad("a scheduled time is " + shortest(v));
  }
  const std::uint32_t n = sys.size();
  std::vector<int> per_species(cfg.species.size(), 0);
  const double tol = 1e-6 * (cfg.box.width + cfg.box.height);
  const double z_floor = has_base ? base.z_min() - base.amplitude - tol : -tol;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::string disk = "disk " + std::to_string(i) + ": ";
    const std::uint32_t sp = sys.kin[i].species;
    if (sp >= cfg.species.size()) {
      bad(disk + "species index " + std::to_string(sp) + ", allowed 0.." +
          std::to_string(cfg.species.size() - 1));
    }
    ++per_species[sp];
    const Kinematics& k = sys.kin[i];
    if (!finite(k.x) || !finite(k.z) || !finite(k.vx) || !finite(k.vz) || !finite(k.t)) {
      bad(disk + "position, velocity or time not finite");
    }
    if (k.t > t_now || k.t < 0.0) bad(disk + "local time " + shortest(k.t) + " outside [0, t]");
    if (!cfg.box.periodic_x && (k.x < -tol || k.x > cfg.box.width + tol)) {
      bad(disk + "x = " + shortest(k.x) + " outside the box");
    }
    if (!cfg.box.periodic_z && (k.z < z_floor || k.z > cfg.box.height + tol)) {
      bad(disk + "z = " + shortest(k.z) + " outside the box");
    }
    // The stored state is at the disk's own time; its cell holds it now.
    const Kinematics now = sys.state_at(i, t_now);
    if (!finite(now.x) || !finite(now.z)) bad(disk + "position now not finite");
    const std::uint32_t saved = grid.cell_of(i), home = cell_for(now.x, now.z);
    const int dc = std::abs(static_cast<int>(grid.column(saved)) - static_cast<int>(grid.column(home)));
    const int dr = std::abs(static_cast<int>(grid.row(saved)) - static_cast<int>(grid.row(home)));
    const bool wrap_c = grid.periodic_x() && dc == static_cast<int>(grid.nx()) - 1;
    const bool wrap_r = grid.periodic_z() && dr == static_cast<int>(grid.nz()) - 1;
    if ((dc > 1 && !wrap_c) || (dr > 1 && !wrap_r)) {
      bad(disk + "cell " + std::to_string(saved) + " does not hold its position");
    }
    const Event e = ev[i].at(loaded_time[i]);
    if (static_cast<int>(e.kind) >= kEventKinds) {
      bad(disk + "event kind " + std::to_string(static_cast<int>(e.kind)));
    }
    if (!(e.time == kNever || (finite(e.time) && e.time >= k.t))) {
      bad(disk + "event time " + shortest(e.time) + " before its own time or not finite");
    }
    // Its next event is never later than what every prediction includes:
    // its next crossing of its own cell's boundary, wall, barrier or base
    // contact (predict_scan()'s own rules, consider_bounds() and
    // consider_obstacles()). A later one (a damaged file, found by
    // fuzz_state) lets the disk fly out of its cell, or through a wall or
    // the base, unseen; with one cell for few disks no crossing bounds it.
    // They are computed afresh from the state now, so a saved one may
    // differ by round-off: 1e-9 of the time, 1e-12 s. The barrier and the
    // base are searched up to the stored event, as a prediction searches
    // them up to its best so far.
    {
      const std::uint32_t col = grid.column(saved), row = grid.row(saved);
      const double r = sys.radius(i);
      Event next;
      consider_bounds(now, r, col, row, next);
      Event obstacle;
      obstacle.time = std::min(next.time, e.time + 1e-9 * std::fabs(e.time) + 1e-12);
      consider_obstacles(now, r, col, row, obstacle);
      if (obstacle.kind != EventKind::kNone) next = obstacle;
      if (next.kind != EventKind::kNone &&
          e.time > next.time + 1e-9 * std::fabs(next.time) + 1e-12) {
        const int kind = static_cast<int>(next.kind);
        const bool crossing = kind >= static_cast<int>(EventKind::kCellLeft) &&
                              kind <= static_cast<int>(EventKind::kCellUp);
        bad(disk + "event at t = " + shortest(e.time) + ", after its next " +
            (crossing ? std::string("cell crossing")
                      : std::string("contact (") + kEventKindNames[kind] + ")") +
            " at t = " + shortest(next.time) + " (every prediction includes it)");
      }
    }
    if (e.kind == EventKind::kDiskDisk && (e.j >= n || e.j == i)) {
      bad(disk + "partner index " + std::to_string(e.j) + ", allowed 0.." +
          std::to_string(n - 1) + " other than itself");
    }
    if (e.kind == EventKind::kBarrier &&
        (e.j >= barriers.size() || e.part == 0 || e.part > static_cast<int>(BarrierPart::kTopEnd))) {
      bad(disk + "barrier " + std::to_string(e.j) + " part " + std::to_string(e.part));
    }
    if (!finite(e.base_velocity)) bad(disk + "base velocity not finite");
    const BestPair& p = ev_pair[i];
    if (p.j != BestPair::kUnknown) {
      const bool none = p.j == BestPair::kNone;
      if (!none && (p.j >= n || p.j == i)) {
        bad(disk + "best pair's partner " + std::to_string(p.j) + ", allowed 0.." +
            std::to_string(n - 1) + " other than itself, or " + std::to_string(BestPair::kNone) +
            " (none)");
      }
      if (none ? p.time != kNever : !(finite(p.time) && p.time >= e.time)) {
        bad(disk + "best pair's time " + shortest(p.time) +
            (none ? " without a partner" : " before its event or not finite"));
      }
    }
  }
  // No two disks meet before the earlier of their events: each prediction
  // tests its neighbours, so a contact is always the event of one of the
  // two (or of a disk that changes first). A later pair of events (a
  // damaged file) lets them pass through each other.
  for (std::uint32_t i = 0; i < n; ++i) {
    const Kinematics a = sys.state_at(i, t_now);
    const std::uint32_t cell = grid.cell_of(i);
    grid.for_each_neighbour_cell(
        grid.column(cell), grid.row(cell), [&](std::uint32_t cc, std::uint32_t rr, int wx, int wz) {
          for (std::uint32_t j = grid.head(grid.cell_index(cc, rr)); j != CellGrid::kNone;
               j = grid.next(j)) {
            if (j <= i) continue;
            const Kinematics o = sys.state_at(j, t_now);
            const double dt =
                disk_disk(o.x + wx * cfg.box.width - a.x, o.z + wz * cfg.box.height - a.z,
                          o.vx - a.vx, o.vz - a.vz, sys.radius(i) + sys.radius(j));
            if (dt == kNever) continue;
            const double meet = t_now + dt, first = std::min(loaded_time[i], loaded_time[j]);
            if (first > meet + 1e-9 * std::fabs(meet) + 1e-12) {
              bad("disks " + std::to_string(i) + " and " + std::to_string(j) + " meet at t = " +
                  shortest(meet) + ", before either's event (t = " + shortest(first) + ")");
            }
          }
        });
  }
  for (std::size_t a = 0; a < cfg.species.size(); ++a) {
    if (per_species[a] != cfg.species[a].count) {
      bad("species " + std::to_string(a) + " has " + std::to_string(per_species[a]) +
          " disks, the config " + std::to_string(cfg.species[a].count));
    }
  }
}

std::uint64_t Simulation::state_hash() const { return impl_->hash(); }

}  // namespace gran
