// Phase diagrams of the mean-field model (figs. phase1 and phase2): the
// regime of a run on a grid of (x, R_MF), the transition lines by bisection
// in R_MF between grid points of different regimes (each probe is a run),
// and the loss of stability of the symmetric state from its eigenvalues
// (Hopf: a complex pair crosses Re = 0; pitchfork: a real eigenvalue does),
// also by bisection. Sweeps run on std::threads (all cores by default).
//
// x is m2/m1 (phase1: m2 = x m1, counts fixed) or N2/N (phase2: N fixed,
// N2 = x N, N1 = N - N2, masses fixed). R_MF is spaced logarithmically.
//
// Onset kind at a transition into or out of oscillation, read from the runs
// beside it: "hopf" when the amplitude at the boundary is below 0.3 of the
// amplitude one grid step inside the band (amplitude -> 0, finite period);
// "infinite-period" when the period at the boundary exceeds 1.5 times the
// one a grid step inside (period -> infinity, finite amplitude); else
// "finite" (amplitude and period jump: hysteretic). Between symmetric and
// asymmetric: "pitchfork" when the symmetric state's leading eigenvalue is
// real and changes sign in the bracket, else "finite".
#pragma once

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/meanfield/mean_field.h"
#include "core/meanfield/mean_field_analysis.h"

namespace gran {

enum class SweepAxis { kMassRatio, kHeavyFraction };
const char* to_string(SweepAxis axis);

struct PhaseSweep {
  MeanFieldParams base;  ///< species 0 light, species 1 heavy
  SweepAxis axis = SweepAxis::kMassRatio;
  double x_min = 1.0, x_max = 10.0;
  int nx = 16;
  double R_min = 0.5, R_max = 80.0;  ///< logarithmic grid
  int ny = 16;
  int bisection_steps = 10;  ///< per transition, halving the log-R bracket
  int threads = 0;           ///< 0: std::thread::hardware_concurrency()
  /// Optional, for a caller on another thread (granserve's phase-diagram
  /// jobs): incremented after every run, grid point or bisection probe.
  std::atomic<int>* runs_done = nullptr;
  /// Optional: once true, the sweep stops before its next run and throws
  /// PhaseSweepCancelled.
  const std::atomic<bool>* cancel = nullptr;
  RegimeOptions run = [] {
    RegimeOptions o;
    o.t_max = 20000.0;  // long enough for 4 cycles of the longest periods seen (~2500 tau_s)
    o.t_cap = 5.0e4;
    return o;
  }();

  /// Every problem, by field name ("sweep.nx", ...), plus those of base.
  std::vector<ConfigIssue> validate() const;
  std::vector<double> xs() const;
  std::vector<double> Rs() const;
  /// The parameters at (x, R_MF).
  MeanFieldParams at(double x, double R) const;
};

struct GridPoint {
  double x = 0.0, R = 0.0;
  Regime regime = Regime::kSymmetric;
  bool converged = false;
  double period = 0.0, amplitude = 0.0;
  double lead_re = 0.0, lead_im = 0.0;  ///< leading eigenvalue of the symmetric state
};

struct TransitionPoint {
  double x = 0.0;
  double R = 0.0;  ///< midpoint of the final bracket
  double R_lo = 0.0, R_hi = 0.0;
  Regime below = Regime::kSymmetric, above = Regime::kSymmetric;
  std::string onset;  ///< hopf | infinite-period | pitchfork | finite
  double period_near = 0.0, amplitude_near = 0.0;  ///< the oscillating side at the boundary
};

struct StabilityPoint {
  double x = 0.0, R = 0.0;
  std::string kind;    ///< "hopf" (complex pair) or "pitchfork" (real)
  double omega = 0.0;  ///< |Im lambda| at the crossing (hopf)
  bool loses = true;   ///< stable below R, unstable above
};

struct PhaseDiagram {
  PhaseSweep sweep;
  std::vector<double> xs, Rs;
  std::vector<GridPoint> grid;  ///< row-major: grid[iy * nx + ix]
  std::vector<TransitionPoint> transitions;
  std::vector<StabilityPoint> stability;  ///< Hopf and pitchfork points of the symmetric state
  int runs = 0;
  int threads = 1;
  double seconds = 0.0;
};

/// Thrown by compute_phase_diagram() when PhaseSweep::cancel turns true.
class PhaseSweepCancelled : public std::runtime_error {
 public:
  PhaseSweepCancelled() : std::runtime_error("phase sweep cancelled") {}
};

/// Classifies one (x, R) point (a full run).
GridPoint classify_point(const PhaseSweep& sweep, double x, double R);
/// The whole diagram. Throws std::invalid_argument listing sweep.validate().
PhaseDiagram compute_phase_diagram(const PhaseSweep& sweep);

}  // namespace gran
