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
// INITIAL STATE
// std::mt19937_64 seeded with config.seed; uniforms from its top 53 bits;
// normals by Box-Muller (not std::normal_distribution, whose algorithm is
// implementation-defined). Species are shuffled, positions are random
// sequential placement without overlap (or a square lattice), velocities
// Maxwellian with each component of variance T/m, so <m v^2/2> = T in 2D.
#include "core/edmd/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>

#include "core/edmd/cell_grid.h"
#include "core/edmd/collide.h"
#include "core/edmd/drive.h"
#include "core/edmd/event_queue.h"
#include "core/util/format.h"
#include "core/edmd/invariants.h"
#include "core/edmd/observers.h"
#include "core/edmd/predict.h"
#include "core/edmd/state_io.h"
#include "core/edmd/system.h"

namespace gran {

namespace {

// Uniform in [0, 1) from the top 53 bits.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Standard normal by Box-Muller (both values used).
struct NormalSampler {
  bool has_spare = false;
  double spare = 0.0;
  double operator()(std::mt19937_64& rng) {
    if (has_spare) {
      has_spare = false;
      return spare;
    }
    double u1 = 0.0;
    do {
      u1 = uniform01(rng);
    } while (u1 <= 0.0);
    const double u2 = uniform01(rng);
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * M_PI * u2;
    spare = r * std::sin(a);
    has_spare = true;
    return r * std::cos(a);
  }
};

// 2: the config gained restitution.base_law and drive.scale (1 still reads).
constexpr int kStateVersion = 2;

constexpr double kCellSlack = 1.0 + 1e-9;
// Cell-crossing hysteresis, as a fraction of the largest diameter: a disk
// changes cell only once its centre is this far beyond the boundary, so a
// disk sitting on a boundary (resting on the base at row 0's top, say)
// cannot cross back and forth at one instant when the crossing times round
// to the current time. Two disks each this far outside their cells stay
// within the cells' slack (1e-9 diameter): no contact is ever missed.
constexpr double kCellHysteresis = 0.25e-9;
constexpr double kCellSpacingFactor = 0.5;

}  // namespace

struct Simulation::Impl {
  SimConfig cfg;
  SamplingDef sampling;

  System sys;
  CellGrid grid;
  EventQueue queue;
  std::vector<Event> ev;      // ev[i]: disk i's earliest event
  std::vector<double> base_vb;  // base velocity of disk i's predicted base contact

  BaseMotion base;
  bool has_base = true;  // false when periodic in z
  std::vector<BarrierGeom> barriers;
  std::vector<std::uint16_t> col_bar_lo, col_bar_hi;  // barrier range per column
  std::uint32_t barrier_rows = 0;                     // rows r < this may touch a barrier
  double r_max = 0.0;
  double cross_eps = 0.0;  // cell-crossing hysteresis, cm
  double v0 = 1.0;
  double v_elastic_base = 0.0;

  double t_now = 0.0;
  std::uint64_t n_events = 0;
  double t_prev_check = 0.0;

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
  void place_initial();
  void setup_observers();
  void predict_all();

  double clock_of(double t) const { return sampling.dt > 0.0 ? t : cycle_of(t); }
  double time_of_clock(double c) const {
    if (sampling.dt > 0.0) return c;
    return nu > 0.0 ? t_ref + (c - cyc_ref) / nu : kNever;
  }
  double cycle_of(double t) const { return cyc_ref + nu * (t - t_ref); }
  double sample_interval() const { return sampling.dt > 0.0 ? sampling.dt : sampling.every_cycles; }
  void set_sample_clocks() {
    const double iv = sample_interval();
    next_sample_clock = (sample_k + 1) * iv;
    next_look_clock = sampling.averages_per_sample > 0
                          ? (look_k + 1) * iv / sampling.averages_per_sample
                          : kNever;
  }

  // --------------------------------------------------------- event loop
  void predict(std::uint32_t i);
  void process(std::uint32_t i);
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
  void save(std::ostream& out) const;
  void load(std::istream& in);
  void validate_loaded() const;
};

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
  build_grid();
  place_initial();
  setup_observers();
  obs.energy_initial = energy_at(0.0);
  obs.k_now = kinetic_at(0.0);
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
  ev.assign(n, Event{});
  base_vb.assign(n, 0.0);
}

void Simulation::Impl::build_grid() {
  // Cell side: at least the largest diameter; in dilute systems half the
  // mean spacing sqrt(area / N), which balances cell crossings against
  // neighbour scans (measured on panels4-C, docs/performance.md).
  const double lx = cfg.box.width, lz = cfg.box.height;
  const double s = std::max(2.0 * r_max * kCellSlack,
                            kCellSpacingFactor * std::sqrt(lx * lz / std::max(1u, sys.size())));
  std::vector<ConfigIssue> issues;
  std::uint32_t nx = std::max<std::uint32_t>(1, static_cast<std::uint32_t>(lx / s));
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
        span > s ? std::min<std::uint32_t>(static_cast<std::uint32_t>(span / s), 1u << 15) : 0;
    nz = 1 + rows_above;
    cz = rows_above > 0 ? span / rows_above : s;
    z0 = zb - cz;
  }
  if (!issues.empty()) throw ConfigError(issues);
  grid.build(sys.size(), 0.0, cx, nx, cfg.box.periodic_x, z0, cz, nz, cfg.box.periodic_z);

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

void Simulation::Impl::place_initial() {
  std::mt19937_64 rng(cfg.seed);
  NormalSampler normal;
  const std::uint32_t n = sys.size();
  // Species, shuffled (Fisher-Yates).
  std::vector<std::uint16_t> sp;
  for (std::size_t s = 0; s < cfg.species.size(); ++s) {
    for (int k = 0; k < cfg.species[s].count; ++k) sp.push_back(static_cast<std::uint16_t>(s));
  }
  for (std::uint32_t i = n; i > 1; --i) {
    const std::uint32_t j = static_cast<std::uint32_t>(uniform01(rng) * i);
    std::swap(sp[i - 1], sp[std::min(j, i - 1)]);
  }
  for (std::uint32_t i = 0; i < n; ++i) sys.species[i] = sp[i];

  const double lx = cfg.box.width, lz = cfg.box.height;
  const double z_floor = has_base ? base.z_max() : 0.0;
  auto fits = [&](std::uint32_t i, double x, double z) {
    const double r = sys.radius(i);
    if (!cfg.box.periodic_x && (x < r || x > lx - r)) return false;
    if (!cfg.box.periodic_z && (z < z_floor + r * (1 + 1e-9) || z > lz - r)) return false;
    for (const BarrierGeom& b : barriers) {
      const double dx = std::max(std::fabs(x - b.x) - 0.5 * b.thickness, 0.0);
      const double dz = std::max(z - b.height, 0.0);
      if (dx * dx + dz * dz < r * r * (1 + 1e-9)) return false;
    }
    const std::uint32_t cell = cell_for(x, z);
    const int col = static_cast<int>(grid.column(cell)), row = static_cast<int>(grid.row(cell));
    for (int dr = -1; dr <= 1; ++dr) {
      int rr = row + dr;
      if (rr < 0 || rr >= static_cast<int>(grid.nz())) {
        if (!grid.periodic_z()) continue;
        rr = (rr + grid.nz()) % grid.nz();
      }
      for (int dc = -1; dc <= 1; ++dc) {
        int cc = col + dc;
        if (cc < 0 || cc >= static_cast<int>(grid.nx())) {
          if (!grid.periodic_x()) continue;
          cc = (cc + grid.nx()) % grid.nx();
        }
        for (std::uint32_t j = grid.head(grid.cell_index(cc, rr)); j != CellGrid::kNone;
             j = grid.next(j)) {
          double dx = sys.kin[j].x - x, dz = sys.kin[j].z - z;
          if (cfg.box.periodic_x) dx -= lx * std::round(dx / lx);
          if (cfg.box.periodic_z) dz -= lz * std::round(dz / lz);
          const double c = (r + sys.radius(j)) * (1 + 1e-9);
          if (dx * dx + dz * dz < c * c) return false;
        }
      }
    }
    return true;
  };
  auto put = [&](std::uint32_t i, double x, double z) {
    sys.kin[i].x = x;
    sys.kin[i].z = z;
    sys.kin[i].t = 0.0;
    grid.insert(i, cell_for(x, z));
  };

  const double x_lo = 0.0, x_span = lx;
  const double z_lo = cfg.box.periodic_z ? 0.0 : z_floor, z_span = lz - z_lo;
  if (cfg.initial.layout == InitialLayout::kRandom) {
    const std::uint64_t kAttempts = 100000;
    for (std::uint32_t i = 0; i < n; ++i) {
      bool placed = false;
      for (std::uint64_t a = 0; a < kAttempts && !placed; ++a) {
        const double x = x_lo + uniform01(rng) * x_span;
        const double z = z_lo + uniform01(rng) * z_span;
        if (fits(i, x, z)) {
          put(i, x, z);
          placed = true;
        }
      }
      if (!placed) {
        throw ConfigError({{"initial.layout", "random",
                            "a density at which disks can be placed at random without overlap: "
                            "disk " + std::to_string(i) + " of " + std::to_string(n) +
                                " found no free place; use \"lattice\", fewer disks or a "
                                "bigger box"}});
      }
    }
  } else {
    // Square lattice filling the box evenly, shrunk (x 0.97) until every disk
    // fits; the densest spacing tried is the largest diameter (+ 1e-6).
    const double d = 2.0 * r_max * (1 + 1e-6);
    double a = std::max(d, std::sqrt(x_span * z_span / n));
    bool done = false;
    for (;;) {
      for (std::uint32_t q = 0; q < n; ++q) grid.remove(q);
      std::uint32_t i = 0;
      for (double z = z_lo + 0.5 * a; z < z_lo + z_span && i < n; z += a) {
        for (double x = x_lo + 0.5 * a; x < x_lo + x_span && i < n; x += a) {
          if (fits(i, x, z)) put(i++, x, z);
        }
      }
      if (i == n) {
        done = true;
        break;
      }
      if (a <= d) break;
      a = std::max(d, a * 0.97);
    }
    if (!done) {
      throw ConfigError({{"initial.layout", "lattice",
                          "a box with room for all disks on a square lattice of spacing " +
                              shortest(d) + "; fewer disks or a bigger box"}});
    }
  }
  // Maxwellian velocities: each component N(0, T/m).
  for (std::uint32_t i = 0; i < n; ++i) {
    const double s = std::sqrt(cfg.initial.temperature / sys.mass(i));
    sys.kin[i].vx = s * normal(rng);
    sys.kin[i].vz = s * normal(rng);
  }
  // Number the disks in cell order (row-major), so that neighbours in space
  // are neighbours in memory: at N = 1e6 this keeps the neighbour scans in
  // cache (disks move slowly against the box size).
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return grid.cell_of(a) < grid.cell_of(b);
  });
  std::vector<Kinematics> kin(n);
  std::vector<std::uint16_t> species(n);
  std::vector<std::uint32_t> cells(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    kin[k] = sys.kin[order[k]];
    species[k] = sys.species[order[k]];
    cells[k] = grid.cell_of(order[k]);
  }
  sys.kin.swap(kin);
  sys.species.swap(species);
  grid.build(n, grid.x0(), grid.cx(), grid.nx(), grid.periodic_x(), grid.z0(), grid.cz(),
             grid.nz(), grid.periodic_z());
  for (std::uint32_t k = n; k-- > 0;) grid.insert(k, cells[k]);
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
  double m_min = sys.species_props[0].mass;
  for (const SpeciesProps& p : sys.species_props) m_min = std::min(m_min, p.mass);
  const double v_thermal = std::sqrt(std::max(cfg.initial.temperature, 0.0) / m_min);
  lay.v_max = std::max({std::sqrt(2.0 * cfg.gravity * cfg.box.height), 8.0 * v_thermal,
                        8.0 * base.max_speed(), 1e-6});
  lay.pressure = cfg.box.periodic_x && cfg.box.periodic_z;
  obs.setup(lay);
}

void Simulation::Impl::predict_all() {
  for (std::uint32_t i = 0; i < sys.size(); ++i) predict(i);
}

// -------------------------------------------------------------- predictions

void Simulation::Impl::predict(std::uint32_t i) {
  const Kinematics k = sys.state_at(i, t_now);
  const double r = sys.radius(i);
  const double g = sys.g;
  const std::uint32_t cell = grid.cell_of(i);
  const std::uint32_t col = grid.column(cell), row = grid.row(cell);
  Event best;
  auto consider = [&](double dt, EventKind kind, std::uint32_t j, std::uint32_t counter) {
    const double te = t_now + dt;
    if (te < best.time) {
      best.time = te;
      best.kind = kind;
      best.j = j;
      best.counter = counter;
    }
  };

  // Cell crossings.
  // Cell crossings, each boundary moved out by the hysteresis cross_eps.
  if (k.vx > 0.0) {
    const double b = grid.right(col);
    if (b != INFINITY) consider(line_x(k.x, k.vx, b + cross_eps), EventKind::kCellRight, 0, 0);
  } else if (k.vx < 0.0) {
    const double b = grid.left(col);
    if (b != -INFINITY) consider(line_x(k.x, k.vx, b - cross_eps), EventKind::kCellLeft, 0, 0);
  }
  {
    const double top = grid.top(row);
    if (top != INFINITY) {
      consider(level_z(k.z, k.vz, g, top + cross_eps, +1), EventKind::kCellUp, 0, 0);
    }
    const double bot = grid.bottom(row);
    if (bot != -INFINITY) {
      consider(level_z(k.z, k.vz, g, bot - cross_eps, -1), EventKind::kCellDown, 0, 0);
    }
  }
  // Walls.
  if (!cfg.box.periodic_x) {
    if (col == 0 && k.vx < 0.0) consider(line_x(k.x, k.vx, r), EventKind::kWallLeft, 0, 0);
    if (col + 1 == grid.nx() && k.vx > 0.0) {
      consider(line_x(k.x, k.vx, cfg.box.width - r), EventKind::kWallRight, 0, 0);
    }
  }
  if (!cfg.box.periodic_z && grid.top(row) + cross_eps > cfg.box.height - r) {
    consider(level_z(k.z, k.vz, g, cfg.box.height - r, +1), EventKind::kWallTop, 0, 0);
  }
  // Neighbours in the 3 x 3 cells (periodic images by cell offset).
  const std::uint32_t nx = grid.nx(), nz = grid.nz();
  for (int dr = -1; dr <= 1; ++dr) {
    int rr = static_cast<int>(row) + dr;
    double shift_z = 0.0;
    if (rr < 0) {
      if (!grid.periodic_z()) continue;
      rr += nz;
      shift_z = -cfg.box.height;
    } else if (rr >= static_cast<int>(nz)) {
      if (!grid.periodic_z()) continue;
      rr -= nz;
      shift_z = cfg.box.height;
    }
    for (int dc = -1; dc <= 1; ++dc) {
      int cc = static_cast<int>(col) + dc;
      double shift_x = 0.0;
      if (cc < 0) {
        if (!grid.periodic_x()) continue;
        cc += nx;
        shift_x = -cfg.box.width;
      } else if (cc >= static_cast<int>(nx)) {
        if (!grid.periodic_x()) continue;
        cc -= nx;
        shift_x = cfg.box.width;
      }
      for (std::uint32_t j = grid.head(grid.cell_index(cc, rr)); j != CellGrid::kNone;
           j = grid.next(j)) {
        if (j == i) continue;
        const Kinematics o = sys.state_at(j, t_now);
        const double dt = disk_disk(o.x + shift_x - k.x, o.z + shift_z - k.z, o.vx - k.vx,
                                    o.vz - k.vz, r + sys.radius(j));
        consider(dt, EventKind::kDiskDisk, j, sys.counter[j]);
      }
    }
  }
  // Barriers (cells near one only), with the best time so far as horizon.
  if (row < barrier_rows && col_bar_hi[col] > col_bar_lo[col]) {
    for (std::uint32_t b = col_bar_lo[col]; b < col_bar_hi[col]; ++b) {
      const BarrierHit hit =
          disk_barrier(k.x, k.z, k.vx, k.vz, g, r, barriers[b], best.time - t_now);
      if (hit.part != BarrierPart::kNone && t_now + hit.dt < best.time) {
        consider(hit.dt, EventKind::kBarrier, b, 0);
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
      base_vb[i] = c.vb;
    }
  }
  ev[i] = best;
  queue.update(i, best.time);
}

// ----------------------------------------------------------------- events

void Simulation::Impl::process(std::uint32_t i) {
  const Event e = ev[i];
  const double t = e.time;
  t_now = t;
  switch (e.kind) {
    case EventKind::kDiskDisk: {
      const std::uint32_t j = e.j;
      if (sys.counter[j] != e.counter) {  // stale: the partner moved on
        ++obs.stale;
        predict(i);
        return;
      }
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
      ++sys.counter[i];
      ++sys.counter[j];
      ++obs.event_counts[static_cast<int>(EventKind::kDiskDisk)];
      const double dpx = mi * (a.vx - vix), dpz = mi * (a.vz - viz);
      const double dp = std::sqrt(dpx * dpx + dpz * dpz);
      double cx = a.x + 0.5 * dx;
      if (cfg.box.periodic_x) cx -= cfg.box.width * std::floor(cx / cfg.box.width);
      obs.on_disk_disk(obs.compartment_of(cx), sys.species[i], sys.species[j], lost,
                       sys.radius(i) + sys.radius(j), dp);
      if (obs.lay.pressure) obs.on_kinetic_change(t, -lost);
      predict(i);
      predict(j);
      return;
    }
    case EventKind::kCellLeft:
    case EventKind::kCellRight:
    case EventKind::kCellDown:
    case EventKind::kCellUp: {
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
      predict(i);
      return;
    }
    case EventKind::kWallLeft:
    case EventKind::kWallRight: {
      sys.advance(i, t);
      Kinematics& k = sys.kin[i];
      obs.dp_left += e.kind == EventKind::kWallLeft ? 2.0 * sys.mass(i) * std::fabs(k.vx) : 0.0;
      obs.dp_right += e.kind == EventKind::kWallRight ? 2.0 * sys.mass(i) * std::fabs(k.vx) : 0.0;
      reflect_wall(k.vx);
      break;
    }
    case EventKind::kWallTop: {
      sys.advance(i, t);
      Kinematics& k = sys.kin[i];
      obs.dp_top += 2.0 * sys.mass(i) * std::fabs(k.vz);
      reflect_wall(k.vz);
      break;
    }
    case EventKind::kBase: {
      sys.advance(i, t);
      Kinematics& k = sys.kin[i];
      const double vb = base_vb[i];
      const double rel = std::fabs(k.vz - vb);
      const double e_base =
          rel < v_elastic_base ? 1.0 : base_restitution(cfg.restitution, rel, v0);
      const double vz_old = k.vz;
      const BaseEnergy be = collide_base(sys.mass(i), vb, e_base, k.vz);
      obs.on_base(be.injected, be.dissipated, sys.mass(i) * std::fabs(k.vz - vz_old));
      if (obs.lay.pressure) obs.on_kinetic_change(t, be.injected - be.dissipated);
      break;
    }
    case EventKind::kBarrier: {
      sys.advance(i, t);
      Kinematics& k = sys.kin[i];
      collide_barrier(barriers[e.j], static_cast<BarrierPart>(e.part), k.x, k.z, k.vx, k.vz);
      break;
    }
    case EventKind::kNone:
      return;
  }
  ++sys.counter[i];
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
  pending_drive = false;
  t_change = kNever;
  // Rebuild the grid (row 0 depends on the stroke) and every prediction.
  for (std::uint32_t i = 0; i < sys.size(); ++i) sys.advance(i, t);
  build_grid();
  for (std::uint32_t i = 0; i < sys.size(); ++i) {
    grid.insert(i, cell_for(sys.kin[i].x, sys.kin[i].z));
  }
  predict_all();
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
    s.counts[c][sys.species[i]] += 1;
    s.kinetic[c][sys.species[i]] += ke;
    s.kinetic_total += ke;
    s.potential_total += m * sys.g * q.z;
  }
  samples.push_back(std::move(s));
}

StopReason Simulation::Impl::advance(double t_end, std::uint64_t max_events) {
  std::uint64_t done = 0;
  for (;;) {
    const double t_ev = queue.top_time();
    const double t_sample = time_of_clock(next_sample_clock);
    const double t_look = time_of_clock(next_look_clock);
    const double t_glob = std::min({t_sample, t_look, t_change});
    if (t_glob <= t_ev && t_glob <= t_end) {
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
        obs.look(sys, tg);
        ++look_k;
        set_sample_clocks();
      }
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

// ---------------------------------------------------------------- save/load

void Simulation::Impl::save(std::ostream& out) const {
  StateWriter w(out);
  w.begin("gransim-state", kStateVersion);
  write_config(w, cfg);
  w.key("sampling");
  w.f64(sampling.every_cycles);
  w.f64(sampling.dt);
  w.i64(sampling.averages_per_sample);
  w.key("clock");
  w.f64(t_now);
  w.u64(n_events);
  w.f64(t_prev_check);
  w.f64(cyc_ref);
  w.f64(t_ref);
  w.f64(nu);
  w.key("drive");
  w.i64(static_cast<int>(base.waveform));
  w.f64(base.amplitude);
  w.f64(base.frequency);
  w.f64(base.phase0);
  w.f64(base.t0);
  w.f64(base.offset);
  w.i64(pending_drive ? 1 : 0);
  w.f64(pending_amplitude);
  w.f64(pending_frequency);
  w.f64(t_change);
  w.key("sampling_clock");
  w.f64(next_sample_clock);
  w.f64(next_look_clock);
  w.u64(sample_k);
  w.u64(look_k);
  w.key("stall");
  w.u64(stall_count);
  w.f64(stall_t);
  const std::uint32_t n = sys.size();
  w.key("disks");
  w.u64(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Kinematics& k = sys.kin[i];
    w.line();
    w.u64(sys.species[i]);
    w.f64(k.x);
    w.f64(k.z);
    w.f64(k.vx);
    w.f64(k.vz);
    w.f64(k.t);
    w.u64(sys.counter[i]);
    w.u64(grid.cell_of(i));
    const Event& e = ev[i];
    w.f64(e.time);
    w.u64(e.j);
    w.u64(e.counter);
    w.u64(static_cast<int>(e.kind));
    w.u64(e.part);
    w.f64(base_vb[i]);
  }
  write_observers(w, obs);
  w.key("samples");
  w.u64(samples.size());
  for (const OccupationSample& s : samples) {
    w.line();
    w.f64(s.t);
    w.f64(s.cycle);
    w.u64(s.events);
    w.f64(s.kinetic_total);
    w.f64(s.potential_total);
    for (std::size_t c = 0; c < s.counts.size(); ++c) {
      for (std::size_t a = 0; a < s.counts[c].size(); ++a) {
        w.i64(s.counts[c][a]);
        w.f64(s.kinetic[c][a]);
      }
    }
  }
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
  // Rebuild the static parts from the config, then overwrite every state.
  cfg = c;
  sampling = s;
  {
    std::vector<ConfigIssue> issues = cfg.validate();
    if (!issues.empty()) throw ConfigError(issues);
  }
  build_geometry();
  r.key("clock");
  t_now = r.f64();
  n_events = r.u64();
  t_prev_check = r.f64();
  cyc_ref = r.f64();
  t_ref = r.f64();
  nu = r.f64();
  r.key("drive");
  base.waveform = static_cast<Waveform>(r.i64());
  base.amplitude = r.f64();
  base.frequency = r.f64();
  base.phase0 = r.f64();
  base.t0 = r.f64();
  base.offset = r.f64();
  pending_drive = r.i64() != 0;
  pending_amplitude = r.f64();
  pending_frequency = r.f64();
  t_change = r.f64();
  r.key("sampling_clock");
  next_sample_clock = r.f64();
  next_look_clock = r.f64();
  sample_k = r.u64();
  look_k = r.u64();
  r.key("stall");
  stall_count = r.u64();
  stall_t = r.f64();
  stall_window = std::max<std::uint64_t>(1000000, 200ull * sys.size());
  build_grid();
  r.key("disks");
  const std::uint64_t n = r.u64();
  if (n != sys.size()) throw StateError("disk count " + std::to_string(n) + " differs from the config's");
  queue.reset(static_cast<std::uint32_t>(n));
  for (std::uint32_t i = 0; i < n; ++i) {
    Kinematics& k = sys.kin[i];
    sys.species[i] = static_cast<std::uint16_t>(r.u64());
    k.x = r.f64();
    k.z = r.f64();
    k.vx = r.f64();
    k.vz = r.f64();
    k.t = r.f64();
    sys.counter[i] = static_cast<std::uint32_t>(r.u64());
    const std::uint64_t cell = r.u64();
    if (cell >= grid.cell_count() || grid.column(static_cast<std::uint32_t>(cell)) >= grid.nx() ||
        grid.row(static_cast<std::uint32_t>(cell)) >= grid.nz()) {
      throw StateError("state file: bad cell index " + std::to_string(cell));
    }
    grid.insert(i, static_cast<std::uint32_t>(cell));
    Event& e = ev[i];
    e.time = r.f64();
    e.j = static_cast<std::uint32_t>(r.u64());
    e.counter = static_cast<std::uint32_t>(r.u64());
    e.kind = static_cast<EventKind>(r.u64());
    e.part = static_cast<std::uint8_t>(r.u64());
    base_vb[i] = r.f64();
  }
  validate_loaded();
  for (std::uint32_t i = 0; i < n; ++i) queue.update(i, ev[i].time);
  setup_observers();
  read_observers(r, obs);
  r.key("samples");
  const std::uint64_t ns = r.u64();
  samples.clear();
  for (std::uint64_t q = 0; q < ns; ++q) {
    OccupationSample sm;
    sm.t = r.f64();
    sm.cycle = r.f64();
    sm.events = r.u64();
    sm.kinetic_total = r.f64();
    sm.potential_total = r.f64();
    sm.counts.assign(cfg.compartments, std::vector<int>(cfg.species.size()));
    sm.kinetic.assign(cfg.compartments, std::vector<double>(cfg.species.size()));
    std::int64_t total = 0;
    for (int cc = 0; cc < cfg.compartments; ++cc) {
      for (std::size_t a = 0; a < cfg.species.size(); ++a) {
        const std::int64_t count = r.i64();
        if (count < 0 || count > static_cast<std::int64_t>(sys.size())) {
          throw StateError("state file: sample " + std::to_string(q) + " counts " +
                           std::to_string(count) + " disks in one compartment");
        }
        total += count;
        sm.counts[cc][a] = static_cast<int>(count);
        sm.kinetic[cc][a] = r.f64();
      }
    }
    if (total != static_cast<std::int64_t>(sys.size()) || !std::isfinite(sm.t) ||
        !std::isfinite(sm.cycle)) {
      throw StateError("state file: sample " + std::to_string(q) + " holds " +
                       std::to_string(total) + " disks of " + std::to_string(sys.size()) +
                       " or a time that is not finite");
    }
    samples.push_back(std::move(sm));
  }
  r.end();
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
    const std::uint32_t sp = sys.species[i];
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
    const Event& e = ev[i];
    if (static_cast<int>(e.kind) >= kEventKinds) {
      bad(disk + "event kind " + std::to_string(static_cast<int>(e.kind)));
    }
    if (!(e.time == kNever || (finite(e.time) && e.time >= k.t))) {
      bad(disk + "event time " + shortest(e.time) + " before its own time or not finite");
    }
    if (e.kind == EventKind::kDiskDisk && (e.j >= n || e.j == i)) {
      bad(disk + "partner index " + std::to_string(e.j) + ", allowed 0.." +
          std::to_string(n - 1) + " other than itself");
    }
    if (e.kind == EventKind::kBarrier &&
        (e.j >= barriers.size() || e.part == 0 || e.part > static_cast<int>(BarrierPart::kTopEnd))) {
      bad(disk + "barrier " + std::to_string(e.j) + " part " + std::to_string(e.part));
    }
    if (!finite(base_vb[i])) bad(disk + "base velocity not finite");
  }
  for (std::size_t a = 0; a < cfg.species.size(); ++a) {
    if (per_species[a] != cfg.species[a].count) {
      bad("species " + std::to_string(a) + " has " + std::to_string(per_species[a]) +
          " disks, the config " + std::to_string(cfg.species[a].count));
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
  s.box_width = m.cfg.box.width;
  s.box_height = m.cfg.box.height;
  s.base_z = m.has_base ? m.base.z(m.t_now) : 0.0;
  for (const BarrierGeom& b : m.barriers) s.barriers.push_back({b.x, b.height, b.thickness});
  for (const SpeciesDef& sd : m.cfg.species) s.species_names.push_back(sd.name);
  s.disks.reserve(m.sys.size());
  for (std::uint32_t i = 0; i < m.sys.size(); ++i) {
    const Kinematics k = m.sys.state_at(i, m.t_now);
    double x = k.x, z = k.z;
    if (m.cfg.box.periodic_x) x -= m.cfg.box.width * std::floor(x / m.cfg.box.width);
    if (m.cfg.box.periodic_z) z -= m.cfg.box.height * std::floor(z / m.cfg.box.height);
    s.disks.push_back({x, z, m.sys.radius(i), m.sys.species[i]});
  }
  return s;
}

Observables Simulation::observables() const {
  return impl_->obs.result(impl_->t_now, impl_->energy_at(impl_->t_now));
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

std::uint64_t Simulation::state_hash() const {
  const Impl& m = *impl_;
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* p, std::size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (std::size_t q = 0; q < n; ++q) {
      h ^= c[q];
      h *= 1099511628211ull;
    }
  };
  for (std::uint32_t i = 0; i < m.sys.size(); ++i) {
    mix(&m.sys.kin[i], sizeof(Kinematics));
    mix(&m.sys.counter[i], sizeof(std::uint32_t));
  }
  mix(&m.t_now, sizeof(double));
  mix(&m.n_events, sizeof(std::uint64_t));
  return h;
}

std::size_t Simulation::memory_bytes() const {
  const Impl& m = *impl_;
  const Observers& o = m.obs;
  const std::size_t obs_bytes =
      sizeof(double) * (o.ke_species.capacity() + o.n_species.capacity() + o.prof_n.capacity() +
                        o.prof_ke.capacity() + o.hist_vx.capacity() + o.hist_vz.capacity() +
                        o.hist_v_out.capacity() + o.hist_com.capacity()) +
      sizeof(std::uint64_t) * o.collisions.capacity();
  return sizeof(Impl) + m.sys.memory_bytes() + m.grid.memory_bytes() + m.queue.memory_bytes() +
         m.ev.capacity() * sizeof(Event) + m.base_vb.capacity() * sizeof(double) +
         m.col_bar_lo.capacity() * 4 + obs_bytes;
}

std::vector<std::string> Simulation::check_invariants() const {
  std::vector<std::string> out = gran::check_invariants(impl_->view());
  impl_->t_prev_check = impl_->t_now;
  return out;
}

void Simulation::save(std::ostream& out) const { impl_->save(out); }

Simulation Simulation::load(std::istream& in) {
  auto impl = std::make_unique<Impl>();
  impl->load(in);
  return Simulation(std::move(impl));
}

}  // namespace gran
