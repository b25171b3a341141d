// Analysis of the mean-field model: integration with CVODE, fixed points by
// Newton (Eigen), their Jacobian and eigenvalues, and the regime of a run.
//
// Reduced coordinates. The counts N_mu = sum_a n_{a,mu} are conserved, so the
// full Jacobian has S zero eigenvalues that say nothing about stability. Both
// Newton and the eigenvalues use z = (n_{a,mu} for a < K-1, every E_{a,mu}),
// with n_{K-1,mu} = N_mu - sum_{a<K-1} n_{a,mu}: J_red = P^T J Q (drop the
// rows of n_{K-1,mu}, and fold its column into the others with a minus sign).
// At a fixed point the eigenvalues do not depend on the choice (n, E) or
// (n, T) of variables (the two Jacobians are similar there).
//
// Regime of a run (the transient rule). The observed quantity is x(t) =
// n_{K-1,0}, the first species in the last compartment (the paper's N_1 in
// the right compartment). CVODE locates the extrema of x (roots of dx/dt).
// - fixed point: at check times a Newton solve from the current state
//   converges to a fixed point whose eigenvalues all have Re < 0 and which is
//   within settle_distance of the state: the run has settled there, however
//   slowly it got there (a damped spiral is an approach, not an oscillation);
//   symmetric or asymmetric by the fixed point found;
// - oscillation: the last `cycles` maxima agree with the maxima one lag p
//   earlier (p = 1..4 allows period-p cycles) in value, in the minimum that
//   follows and in spacing, to cycle_tol relative, with peak-to-peak amplitude
//   at least min_amplitude N_0: the period is the time of the p lags;
// - otherwise the run goes on to t_max (extended to 30/|Re lambda| of the
//   symmetric state when that is longer, capped by t_cap): then the verdict
//   is the best available and `converged` is false.
#pragma once

#include <complex>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/meanfield/cvode_integrator.h"
#include "core/meanfield/mean_field.h"

namespace gran {

enum class Regime { kSymmetric, kAsymmetric, kOscillating };
const char* to_string(Regime regime);

/// CVODE options for a model: its rtol, atol scaled per component (N_mu for
/// n, N_mu T_mus for E), positivity constraints on every component.
CvodeIntegrator::Options solver_options(const MeanFieldModel& model);

/// States at the given increasing times (times[0] may equal t0 = 0).
std::vector<std::vector<double>> integrate(const MeanFieldModel& model,
                                           const std::vector<double>& y0,
                                           const std::vector<double>& times);

/// The reduced Jacobian (see the top of this file) at state y.
Eigen::MatrixXd reduced_jacobian(const MeanFieldModel& model, const std::vector<double>& y);

struct FixedPoint {
  std::vector<double> state;                       ///< full packed state
  std::vector<std::complex<double>> eigenvalues;   ///< of J_red, by Re descending
  bool converged = false;
  bool stable = false;     ///< every Re(lambda) < 0
  bool symmetric = false;  ///< equal n and T in every compartment (1e-6 relative)
  double residual = 0.0;   ///< scaled max-norm of f at state
};

/// Eigenvalues etc. of the fixed point at y (no Newton).
FixedPoint analyse_fixed_point(const MeanFieldModel& model, const std::vector<double>& y);
/// Newton (damped, positivity kept) on the reduced system from guess.
FixedPoint newton_fixed_point(const MeanFieldModel& model, const std::vector<double>& guess,
                              int max_iterations = 60);
/// The symmetric fixed point with its eigenvalues.
FixedPoint symmetric_fixed_point(const MeanFieldModel& model);
/// Scaled max-norm of f(y): n rows by N_mu/tau_s, E rows by N_mu T_mus/tau_s.
double scaled_residual(const MeanFieldModel& model, const std::vector<double>& y);

struct RegimeOptions {
  double t_max = 4000.0;       ///< horizon, units tau_s
  double t_cap = 2.0e6;        ///< cap of the horizon extended by slow eigenvalues
  bool stop_when_settled = true;
  bool extend_for_slow_modes = true;
  double check_interval = 20.0;    ///< how often the fixed-point test runs
  double settle_distance = 1e-4;   ///< relative to N_mu (and N_mu T_mus for E)
  double cycle_tol = 1e-4;         ///< relative agreement of successive cycles
  int cycles = 3;                  ///< lagged agreements required
  double min_amplitude = 1e-3;     ///< peak-to-peak, relative to N_0
  double output_interval = 0.0;    ///< > 0: observer called at multiples of it
  long max_steps = 2000000;        ///< a run stops (not converged) after this many steps
  double output_until = 0.0;       ///< last output time; 0: t_max (the run goes at least there)
};

struct RegimeResult {
  Regime regime = Regime::kSymmetric;
  bool converged = false;
  double period = 0.0;     ///< tau_s; 0 when not oscillating
  double amplitude = 0.0;  ///< half peak-to-peak of x(t); 0 when not oscillating
  double t_end = 0.0;      ///< where the run stopped
  std::vector<double> final_state;
  FixedPoint symmetric;                   ///< always computed
  std::vector<FixedPoint> fixed_points;   ///< symmetric first, then the one settled at
  std::vector<double> maxima_t, maxima_x; ///< extrema of x(t) (maxima)
  std::vector<double> minima_t, minima_x;
  long steps = 0;
  std::string note;  ///< how the verdict was reached, for humans
};

/// Observer of a run: (t, y) at each output time.
using MeanFieldObserver = std::function<void(double t, const double* y)>;

/// Runs the model from its initial state and classifies the regime.
RegimeResult classify_run(const MeanFieldModel& model, const RegimeOptions& options,
                          const MeanFieldObserver& observer = {});

}  // namespace gran
