#include "core/meanfield/phase_diagram.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/util/parallel.h"
#include "core/util/format.h"

namespace gran {
namespace {

std::pair<double, double> lead_eigenvalue(const PhaseSweep& sweep, double x, double R) {
  MeanFieldModel model(sweep.at(x, R));
  const FixedPoint fp = symmetric_fixed_point(model);
  return {fp.eigenvalues.front().real(), std::fabs(fp.eigenvalues.front().imag())};
}

}  // namespace

const char* to_string(SweepAxis axis) {
  switch (axis) {
    case SweepAxis::kMassRatio:
      return "mass_ratio";
    case SweepAxis::kHeavyFraction:
      return "heavy_fraction";
  }
  return "?";
}

std::vector<ConfigIssue> PhaseSweep::validate() const {
  std::vector<ConfigIssue> out = base.validate();
  auto bad = [&](const char* f, double v, const char* allowed) {
    out.push_back({f, shortest(v), allowed});
  };
  if (base.species.size() != 2)
    out.push_back({"species", std::to_string(base.species.size()) + " species",
                   "exactly 2 (light, heavy) for a phase diagram"});
  if (nx < 1 || nx > 1024) bad("sweep.nx", nx, "an integer in [1, 1024]");
  if (ny < 2 || ny > 1024) bad("sweep.ny", ny, "an integer in [2, 1024]");
  if (!(std::isfinite(x_min) && x_min > 0.0)) bad("sweep.x_min", x_min, "> 0");
  if (!(std::isfinite(x_max) && x_max >= x_min)) bad("sweep.x_max", x_max, ">= sweep.x_min");
  if (axis == SweepAxis::kHeavyFraction && !(x_max < 1.0))
    bad("sweep.x_max", x_max, "< 1 (N2/N; N1 must stay > 0)");
  if (!(std::isfinite(R_min) && R_min > 0.0)) bad("sweep.R_min", R_min, "> 0");
  if (!(std::isfinite(R_max) && R_max > R_min)) bad("sweep.R_max", R_max, "> sweep.R_min");
  if (bisection_steps < 0 || bisection_steps > 60)
    bad("sweep.bisection_steps", bisection_steps, "an integer in [0, 60]");
  if (threads < 0 || threads > 256) bad("sweep.threads", threads, "an integer in [0, 256]");
  if (!(run.t_max > 0.0)) bad("sweep.t_max", run.t_max, "> 0");
  return out;
}

std::vector<double> PhaseSweep::xs() const {
  std::vector<double> v(nx);
  for (int i = 0; i < nx; ++i)
    v[i] = nx == 1 ? x_min : x_min + (x_max - x_min) * i / (nx - 1.0);
  return v;
}

std::vector<double> PhaseSweep::Rs() const {
  std::vector<double> v(ny);
  for (int j = 0; j < ny; ++j) v[j] = R_min * std::pow(R_max / R_min, j / (ny - 1.0));
  return v;
}

MeanFieldParams PhaseSweep::at(double x, double R) const {
  MeanFieldParams p = base;
  p.eta_given = false;
  p.R_MF = R;
  if (axis == SweepAxis::kMassRatio) {
    p.species[1].mass = x * p.species[0].mass;
  } else {
    const double N = base.species[0].count + base.species[1].count;
    p.species[1].count = x * N;
    p.species[0].count = N - x * N;
  }
  return p;
}

GridPoint classify_point(const PhaseSweep& sweep, double x, double R) {
  MeanFieldModel model(sweep.at(x, R));
  const RegimeResult r = classify_run(model, sweep.run);
  GridPoint g;
  g.x = x;
  g.R = R;
  g.regime = r.regime;
  g.converged = r.converged;
  g.period = r.period;
  g.amplitude = r.amplitude;
  g.lead_re = r.symmetric.eigenvalues.front().real();
  g.lead_im = std::fabs(r.symmetric.eigenvalues.front().imag());
  return g;
}

PhaseDiagram compute_phase_diagram(const PhaseSweep& sweep) {
  const auto issues = sweep.validate();
  if (!issues.empty()) throw ConfigError(issues, "phase sweep");
  const auto t0 = std::chrono::steady_clock::now();
  PhaseDiagram d;
  d.sweep = sweep;
  d.xs = sweep.xs();
  d.Rs = sweep.Rs();
  d.threads = thread_count(sweep.threads);
  const int nx = sweep.nx, ny = sweep.ny;
  d.grid.resize(static_cast<size_t>(nx) * ny);
  std::atomic<int> runs{0};
  // Every run goes through here: the cancel check and the counters.
  const auto run = [&](double x, double R) {
    if (sweep.cancel && sweep.cancel->load()) throw PhaseSweepCancelled();
    GridPoint g = classify_point(sweep, x, R);
    ++runs;
    if (sweep.runs_done) ++*sweep.runs_done;
    return g;
  };

  // 1. The grid.
  parallel_for(static_cast<std::size_t>(nx * ny), d.threads, [&](std::size_t k_) {
    const int k = static_cast<int>(k_);
    const int ix = k % nx, iy = k / nx;
    d.grid[k] = run(d.xs[ix], d.Rs[iy]);
  });

  // 2. Per column: transitions by bisection in log R, and the stability
  //    boundary of the symmetric state by bisection on Re(lambda_lead).
  std::vector<std::vector<TransitionPoint>> col_trans(nx);
  std::vector<std::vector<StabilityPoint>> col_stab(nx);
  parallel_for(static_cast<std::size_t>(nx), d.threads, [&](std::size_t ix_) {
    const int ix = static_cast<int>(ix_);
    const double x = d.xs[ix];
    for (int iy = 0; iy + 1 < ny; ++iy) {
      const GridPoint& a = d.grid[iy * nx + ix];
      const GridPoint& b = d.grid[(iy + 1) * nx + ix];
      // Stability of the symmetric state (no runs, eigenvalues only).
      if ((a.lead_re < 0.0) != (b.lead_re < 0.0)) {
        double lo = a.R, hi = b.R;
        const bool lo_stable = a.lead_re < 0.0;
        std::pair<double, double> ev{0.0, 0.0};
        for (int s = 0; s < 40; ++s) {
          const double mid = std::sqrt(lo * hi);
          ev = lead_eigenvalue(sweep, x, mid);
          if ((ev.first < 0.0) == lo_stable) lo = mid;
          else hi = mid;
        }
        StabilityPoint sp;
        sp.x = x;
        sp.R = std::sqrt(lo * hi);
        ev = lead_eigenvalue(sweep, x, sp.R);
        sp.omega = ev.second;
        // A complex pair crossing has |Im| well above the bracket's resolution.
        sp.kind = ev.second > 1e-8 ? "hopf" : "pitchfork";
        sp.loses = lo_stable;
        col_stab[ix].push_back(sp);
      }
    }
    for (int iy = 0; iy + 1 < ny; ++iy) {
      const GridPoint& a = d.grid[iy * nx + ix];
      const GridPoint& b = d.grid[(iy + 1) * nx + ix];
      if (a.regime != b.regime) {
        GridPoint lo = a, hi = b;
        for (int s = 0; s < sweep.bisection_steps; ++s) {
          const double mid = std::sqrt(lo.R * hi.R);
          GridPoint m = run(x, mid);
          if (m.regime == lo.regime) lo = m;
          else hi = m;  // m differs from lo: a boundary lies in [lo, m]
        }
        TransitionPoint t;
        t.x = x;
        t.R_lo = lo.R;
        t.R_hi = hi.R;
        t.R = std::sqrt(lo.R * hi.R);
        t.below = lo.regime;
        t.above = hi.regime;
        const bool osc_lo = lo.regime == Regime::kOscillating;
        const bool osc_hi = hi.regime == Regime::kOscillating;
        if (osc_lo || osc_hi) {
          const GridPoint& edge = osc_lo ? lo : hi;
          // One grid step into the band (the grid point on the oscillating
          // side, or one further if that is the bracket end itself).
          const GridPoint& inside = osc_lo ? a : b;
          int k2 = osc_lo ? iy - 1 : iy + 2;
          const GridPoint* deeper = &inside;
          if (k2 >= 0 && k2 < ny && d.grid[k2 * nx + ix].regime == Regime::kOscillating &&
              std::fabs(std::log(inside.R / edge.R)) < 1e-9)
            deeper = &d.grid[k2 * nx + ix];
          t.period_near = edge.period;
          t.amplitude_near = edge.amplitude;
          if (deeper->amplitude > 0.0 && edge.amplitude < 0.3 * deeper->amplitude)
            t.onset = "hopf";
          else if (deeper->period > 0.0 && edge.period > 1.5 * deeper->period)
            t.onset = "infinite-period";
          else
            t.onset = "finite";
        } else {
          // A pitchfork of the symmetric state (real eigenvalue through 0)
          // within 2 % of the bracket: runs there slow down critically, so
          // the run-based edge and the eigenvalue point differ slightly.
          t.onset = "finite";
          for (const auto& sp : col_stab[ix])
            if (sp.kind == "pitchfork" && std::fabs(std::log(sp.R / t.R)) < 0.02)
              t.onset = "pitchfork";
        }
        col_trans[ix].push_back(t);
      }
    }
  });
  for (int ix = 0; ix < nx; ++ix) {
    d.transitions.insert(d.transitions.end(), col_trans[ix].begin(), col_trans[ix].end());
    d.stability.insert(d.stability.end(), col_stab[ix].begin(), col_stab[ix].end());
  }
  d.runs = runs;
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

}  // namespace gran
