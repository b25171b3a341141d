#include "core/meanfield/mean_field_analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gran {
namespace {

// Scales of the components: n rows by N_mu, E rows by N_mu T_mus.
std::vector<double> component_scales(const MeanFieldModel& m) {
  std::vector<double> s(m.dimension());
  for (int a = 0; a < m.compartments(); ++a)
    for (int mu = 0; mu < m.species(); ++mu) {
      const double N = m.params().species[mu].count;
      s[m.index_n(a, mu)] = N;
      s[m.index_e(a, mu)] = N * m.threshold_temperature(mu);
    }
  return s;
}

// The reduced coordinates: every index except n_{K-1,mu}.
std::vector<int> kept_indices(const MeanFieldModel& m) {
  std::vector<int> keep;
  const int last = m.compartments() - 1;
  for (int i = 0; i < m.dimension(); ++i) {
    bool drop = false;
    for (int mu = 0; mu < m.species(); ++mu)
      if (i == m.index_n(last, mu)) drop = true;
    if (!drop) keep.push_back(i);
  }
  return keep;
}

double scaled_distance(const std::vector<double>& a, const std::vector<double>& b,
                       const std::vector<double>& scale) {
  double d = 0.0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]) / scale[i]);
  return d;
}

bool is_symmetric(const MeanFieldModel& m, const std::vector<double>& y) {
  for (int mu = 0; mu < m.species(); ++mu) {
    const double N = m.params().species[mu].count;
    const double T0 = m.T(y.data(), 0, mu);
    for (int a = 0; a < m.compartments(); ++a) {
      if (std::fabs(y[m.index_n(a, mu)] - N / m.compartments()) > 1e-6 * N) return false;
      if (std::fabs(m.T(y.data(), a, mu) - T0) > 1e-6 * T0) return false;
    }
  }
  return true;
}

}  // namespace

const char* to_string(Regime regime) {
  switch (regime) {
    case Regime::kSymmetric:
      return "symmetric";
    case Regime::kAsymmetric:
      return "asymmetric";
    case Regime::kOscillating:
      return "oscillating";
  }
  return "?";
}

CvodeIntegrator::Options solver_options(const MeanFieldModel& model) {
  CvodeIntegrator::Options o;
  o.rtol = model.params().rtol;
  o.atol = component_scales(model);
  for (double& a : o.atol) a *= model.params().atol;
  o.positive = true;
  return o;
}

namespace {
CvodeIntegrator make_integrator(const MeanFieldModel& model, const std::vector<double>& y0) {
  return CvodeIntegrator(
      model.dimension(), [&model](double, const double* y, double* f) { return model.rhs(y, f); },
      [&model](double, const double* y, double* J) { return model.jacobian(y, J); },
      solver_options(model), 0.0, y0.data());
}
}  // namespace

std::vector<std::vector<double>> integrate(const MeanFieldModel& model,
                                           const std::vector<double>& y0,
                                           const std::vector<double>& times) {
  if (static_cast<int>(y0.size()) != model.dimension())
    throw std::invalid_argument("integrate: state has " + std::to_string(y0.size()) +
                                " entries, the model " + std::to_string(model.dimension()));
  CvodeIntegrator I = make_integrator(model, y0);
  std::vector<std::vector<double>> out;
  std::vector<double> y(y0);
  double t = 0.0;
  for (double tout : times) {
    if (tout < t) throw std::invalid_argument("integrate: times must increase");
    if (tout > t) I.advance(tout, y.data(), &t);
    out.push_back(y);
  }
  return out;
}

double scaled_residual(const MeanFieldModel& model, const std::vector<double>& y) {
  std::vector<double> f(model.dimension());
  if (!model.rhs(y.data(), f.data())) return std::numeric_limits<double>::infinity();
  const auto scale = component_scales(model);
  const double tau = model.params().tau_s;
  double r = 0.0;
  for (size_t i = 0; i < f.size(); ++i) r = std::max(r, std::fabs(f[i]) * tau / scale[i]);
  return r;
}

Eigen::MatrixXd reduced_jacobian(const MeanFieldModel& model, const std::vector<double>& y) {
  const int D = model.dimension();
  std::vector<double> J(D * D);
  if (!model.jacobian(y.data(), J.data()))
    throw std::invalid_argument("reduced_jacobian: state with n or E not > 0");
  const auto keep = kept_indices(model);
  const int d = static_cast<int>(keep.size());
  const int last = model.compartments() - 1;
  Eigen::MatrixXd Jr(d, d);
  for (int r = 0; r < d; ++r)
    for (int c = 0; c < d; ++c) {
      const int i = keep[r], j = keep[c];
      double v = J[j * D + i];
      for (int mu = 0; mu < model.species(); ++mu)
        for (int a = 0; a < last; ++a)
          if (j == model.index_n(a, mu)) v -= J[model.index_n(last, mu) * D + i];
      Jr(r, c) = v;
    }
  return Jr;
}

FixedPoint analyse_fixed_point(const MeanFieldModel& model, const std::vector<double>& y) {
  FixedPoint fp;
  fp.state = y;
  fp.residual = scaled_residual(model, y);
  fp.converged = fp.residual < 1e-9;
  const Eigen::MatrixXd Jr = reduced_jacobian(model, y);
  Eigen::EigenSolver<Eigen::MatrixXd> es(Jr, false);
  if (es.info() != Eigen::Success) throw std::runtime_error("eigenvalues did not converge");
  for (int i = 0; i < es.eigenvalues().size(); ++i) fp.eigenvalues.push_back(es.eigenvalues()[i]);
  std::sort(fp.eigenvalues.begin(), fp.eigenvalues.end(),
            [](auto a, auto b) { return a.real() > b.real(); });
  fp.stable = !fp.eigenvalues.empty() && fp.eigenvalues.front().real() < 0.0;
  fp.symmetric = is_symmetric(model, y);
  return fp;
}

FixedPoint newton_fixed_point(const MeanFieldModel& model, const std::vector<double>& guess,
                              int max_iterations) {
  const auto keep = kept_indices(model);
  const auto scale = component_scales(model);
  const int d = static_cast<int>(keep.size());
  const int D = model.dimension();
  const int K = model.compartments(), S = model.species();
  const double tau = model.params().tau_s;
  // Project the guess onto the conserved counts, then iterate on the kept rows.
  std::vector<double> y(guess);
  for (int mu = 0; mu < S; ++mu) {
    double sum = 0.0;
    for (int a = 0; a < K - 1; ++a) sum += y[model.index_n(a, mu)];
    y[model.index_n(K - 1, mu)] = model.params().species[mu].count - sum;
  }
  std::vector<double> f(D);
  auto norm_at = [&](const std::vector<double>& s) {
    if (!model.rhs(s.data(), f.data())) return std::numeric_limits<double>::infinity();
    double r = 0.0;
    for (int k = 0; k < d; ++k) r = std::max(r, std::fabs(f[keep[k]]) * tau / scale[keep[k]]);
    return r;
  };
  double norm = norm_at(y);
  bool ok = std::isfinite(norm);
  for (int it = 0; ok && it < max_iterations && norm > 1e-13; ++it) {
    model.rhs(y.data(), f.data());
    Eigen::VectorXd F(d);
    for (int k = 0; k < d; ++k) F[k] = f[keep[k]];
    const Eigen::MatrixXd Jr = reduced_jacobian(model, y);
    const Eigen::VectorXd dz = Jr.partialPivLu().solve(-F);
    if (!dz.allFinite()) {
      ok = false;
      break;
    }
    double lam = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 30; ++ls, lam *= 0.5) {
      std::vector<double> trial(y);
      for (int k = 0; k < d; ++k) trial[keep[k]] += lam * dz[k];
      bool positive = true;
      for (int mu = 0; mu < S; ++mu) {
        double sum = 0.0;
        for (int a = 0; a < K - 1; ++a) sum += trial[model.index_n(a, mu)];
        trial[model.index_n(K - 1, mu)] = model.params().species[mu].count - sum;
      }
      for (double v : trial) positive = positive && v > 0.0;
      if (!positive) continue;
      const double tn = norm_at(trial);
      if (tn < norm || (ls == 29 && std::isfinite(tn))) {
        y = trial;
        norm = tn;
        accepted = true;
        break;
      }
    }
    if (!accepted) ok = false;
  }
  if (!ok || !std::isfinite(norm)) {
    FixedPoint fail;
    fail.state = y;
    fail.residual = norm;
    return fail;  // not converged; no eigenvalues at an invalid or unsettled state
  }
  FixedPoint fp = analyse_fixed_point(model, y);
  fp.converged = fp.residual < 1e-9;
  return fp;
}

FixedPoint symmetric_fixed_point(const MeanFieldModel& model) {
  return analyse_fixed_point(model, model.symmetric_state());
}

namespace {

/// The time in (lo, hi] at which the slope of x = y[ix] leaves the sign
/// `before`, by bisection on the last step's interpolating polynomial
/// (`d1` holds its derivative).
double extremum_time(CvodeIntegrator& I, int ix, double lo, double hi, int before,
                     std::vector<double>& d1) {
  for (int k = 0; k < 60 && hi - lo > 1e-12 * std::max(1.0, hi); ++k) {
    const double mid = 0.5 * (lo + hi);
    I.dense_output(mid, 1, d1.data());
    const double gm = d1[ix];
    if ((gm > 0.0) - (gm < 0.0) == before)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

/// The time in (lo, hi] at which x = y[ix] crosses x_sym upwards, the same way.
double crossing_time(CvodeIntegrator& I, int ix, double x_sym, double lo, double hi,
                     std::vector<double>& y) {
  for (int k = 0; k < 60 && hi - lo > 1e-12 * std::max(1.0, hi); ++k) {
    const double mid = 0.5 * (lo + hi);
    I.dense_output(mid, 0, y.data());
    if (y[ix] - x_sym < 0.0)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

/// Whether the last maxima and minima of x repeat, for a lag of 1 to 4
/// maxima, as a limit cycle (opt.cycles of them, within opt.cycle_tol, of
/// amplitude at least opt.min_amplitude N0); then sets res.period and
/// res.amplitude.
bool repeats_as_limit_cycle(RegimeResult& res, const RegimeOptions& opt, double N0) {
  const int n = static_cast<int>(res.maxima_x.size());
  for (int p = 1; p <= 4; ++p) {
    if (n < opt.cycles + 2 * p) continue;
    bool agree = true;
    const double P = res.maxima_t[n - 1] - res.maxima_t[n - 1 - p];
    for (int j = 0; j < opt.cycles && agree; ++j) {
      const int k = n - 1 - j;
      if (std::fabs(res.maxima_x[k] - res.maxima_x[k - p]) > opt.cycle_tol * N0) agree = false;
      const double Pk = res.maxima_t[k] - res.maxima_t[k - p];
      if (std::fabs(Pk - P) > opt.cycle_tol * P) agree = false;
    }
    if (!agree) continue;
    // Amplitude over the last p lags, from the minima inside them.
    const double t0 = res.maxima_t[n - 1 - p], t1 = res.maxima_t[n - 1];
    double hi = -1e300, lo = 1e300;
    for (int k = n - 1 - p; k < n; ++k) hi = std::max(hi, res.maxima_x[k]);
    for (size_t k = 0; k < res.minima_t.size(); ++k)
      if (res.minima_t[k] >= t0 && res.minima_t[k] <= t1) lo = std::min(lo, res.minima_x[k]);
    if (lo > hi || hi - lo < opt.min_amplitude * N0) continue;
    // The minima must repeat too (a decaying envelope moves them).
    std::vector<double> mins;
    for (size_t k = 0; k < res.minima_t.size(); ++k)
      if (res.minima_t[k] >= res.maxima_t[n - 1 - 2 * p]) mins.push_back(res.minima_x[k]);
    if (mins.size() < static_cast<size_t>(2 * p)) continue;
    const double m1 = mins[mins.size() - 1], m0 = mins[mins.size() - 1 - p];
    if (std::fabs(m1 - m0) > opt.cycle_tol * N0) continue;
    // And the swing itself must repeat relative to its own size: a slowly
    // shrinking spiral of small amplitude fails here, whatever N0 is.
    const double swing1 = res.maxima_x[n - 1] - m1, swing0 = res.maxima_x[n - 1 - p] - m0;
    if (std::fabs(swing1 - swing0) > opt.cycle_tol * std::fabs(swing1)) continue;
    res.period = P;
    res.amplitude = 0.5 * (hi - lo);
    return true;
  }
  return false;
}

/// The verdict of a run that neither settled nor repeated within its horizon,
/// from its final state y at time t, its upward crossings of the symmetric
/// plane and the symmetric state's leading eigenvalue `lead`.
void unconverged_verdict(const MeanFieldModel& model, const RegimeOptions& opt,
                         const std::vector<double>& y, double t,
                         const std::vector<double>& crossings, bool step_limit, double lead,
                         RegimeResult& res) {
  const int K = model.compartments();
  const int ix = model.index_n(K - 1, 0);
  const double N0 = model.params().species[0].count;
  const auto scale = component_scales(model);
  res.converged = false;
  if (step_limit)
    res.note = "step limit (" + std::to_string(opt.max_steps) +
               ") reached at t = " + std::to_string(t) + "; ";
  FixedPoint fp = newton_fixed_point(model, y, 60);
  const int nc = static_cast<int>(crossings.size());
  if (nc >= 3) {
    // Still swinging through the symmetric plane: the last crossing is recent
    // on the scale of the last interval, and the interval is not stretching
    // without bound (which would be an approach to an asymmetric state).
    const double P = crossings[nc - 1] - crossings[nc - 2];
    const double P0 = crossings[nc - 2] - crossings[nc - 3];
    if (t - crossings[nc - 1] < 2.0 * P && P < 3.0 * P0) {
      double hi = -1e300, lo = 1e300;
      for (size_t k = 0; k < res.maxima_t.size(); ++k)
        if (res.maxima_t[k] >= crossings[nc - 2]) hi = std::max(hi, res.maxima_x[k]);
      for (size_t k = 0; k < res.minima_t.size(); ++k)
        if (res.minima_t[k] >= crossings[nc - 2]) lo = std::min(lo, res.minima_x[k]);
      if (hi > lo) {
        res.regime = Regime::kOscillating;
        res.period = P;
        res.amplitude = 0.5 * (hi - lo);
        res.note +=
            "oscillating through the symmetric plane; cycle not converged within the horizon";
        return;
      }
    }
  }
  if (fp.converged && fp.stable) {
    res.regime = fp.symmetric ? Regime::kSymmetric : Regime::kAsymmetric;
    if (!fp.symmetric) res.fixed_points.push_back(fp);
    res.note += "approaching a stable fixed point, not reached within the horizon";
    return;
  }
  const bool near_symmetric = scaled_distance(res.symmetric.state, y, scale) < 0.05;
  if (nc >= 2 && !near_symmetric) {
    res.regime = Regime::kOscillating;
    res.period = crossings[nc - 1] - crossings[nc - 2];
    double hi = -1e300, lo = 1e300;
    for (double v : res.maxima_x) hi = std::max(hi, v);
    for (double v : res.minima_x) lo = std::min(lo, v);
    res.amplitude = hi > lo ? 0.5 * (hi - lo) : 0.0;
    res.note += "long swings through the symmetric plane, fewer than three within the horizon";
    return;
  }
  if (lead > 0.0 && res.symmetric.eigenvalues.front().imag() == 0.0) {
    res.regime = Regime::kAsymmetric;
    res.note += std::string(near_symmetric ? "frozen near" : "slowly leaving") +
                " the unstable symmetric state (real leading eigenvalue " + std::to_string(lead) +
                "): symmetry breaks on a time longer than the horizon";
    return;
  }
  const bool sym_now = std::fabs(y[ix] - N0 / K) < 1e-3 * N0;
  res.regime = sym_now ? Regime::kSymmetric : Regime::kAsymmetric;
  res.note += "undecided within the horizon; verdict from the final state";
}

}  // namespace

RegimeResult classify_run(const MeanFieldModel& model, const RegimeOptions& opt,
                          const MeanFieldObserver& observer) {
  RegimeResult res;
  const int K = model.compartments();
  const int ix = model.index_n(K - 1, 0);
  const double N0 = model.params().species[0].count;
  const auto scale = component_scales(model);
  res.symmetric = symmetric_fixed_point(model);
  res.fixed_points.push_back(res.symmetric);

  double horizon = opt.t_max;
  const double lead = res.symmetric.eigenvalues.empty() ? 0.0
                                                         : res.symmetric.eigenvalues.front().real();
  if (opt.extend_for_slow_modes && lead != 0.0)
    horizon = std::max(horizon, std::min(opt.t_cap, 30.0 / std::fabs(lead)));

  std::vector<double> y = model.initial_state();
  CvodeIntegrator I = make_integrator(model, y);
  const int D = model.dimension();
  std::vector<double> d1(D), ybuf(D);
  // dx/dt on the last step's interpolating polynomial.
  auto slope = [&](double s) {
    I.dense_output(s, 1, d1.data());
    return d1[ix];
  };

  auto done_oscillating = [&] { return repeats_as_limit_cycle(res, opt, N0); };

  double t = 0.0;
  long out_index = 0;  // outputs at (out_index + 1) * output_interval: no drift
  double next_out = opt.output_interval > 0.0 ? opt.output_interval : 2.0 * horizon + 1.0;
  double next_check = opt.check_interval;
  if (observer) observer(0.0, y.data());
  bool settled = false, oscillating = false;
  // With an observer every output time up to t_max is written.
  const double t_out_end = opt.output_until > 0.0 ? opt.output_until : opt.t_max;
  const double t_min = observer ? t_out_end : 0.0;
  horizon = std::max(horizon, t_min);
  FixedPoint settled_fp;
  double t_prev = 0.0;
  int sign_prev = 0;
  const double x_sym = N0 / K;
  double c_prev = y[ix] - x_sym;
  std::vector<double> crossings;
  {
    model.rhs(y.data(), d1.data());
    sign_prev = (d1[ix] > 0.0) - (d1[ix] < 0.0);
  }
  long nsteps = 0;
  bool step_limit = false;
  while (t < horizon) {
    if (++nsteps > opt.max_steps) {
      step_limit = true;  // never hang: say so in the verdict
      break;
    }
    I.step(horizon, y.data(), &t);
    const double g = slope(t);
    const int sign = (g > 0.0) - (g < 0.0);
    if (sign != 0 && sign_prev != 0 && sign != sign_prev) {
      // An extremum of x in (t_prev, t]: bisection on the interpolated slope.
      const double te = extremum_time(I, ix, t_prev, t, sign_prev, d1);
      I.dense_output(te, 0, ybuf.data());
      if (sign_prev > 0) {
        res.maxima_t.push_back(te);
        res.maxima_x.push_back(ybuf[ix]);
        if (done_oscillating()) oscillating = true;
      } else {
        res.minima_t.push_back(te);
        res.minima_x.push_back(ybuf[ix]);
      }
    }
    if (sign != 0) sign_prev = sign;
    // Upward crossings of the symmetric plane x = N0/K (a Poincare section).
    const double c_now = y[ix] - x_sym;
    if (c_prev < 0.0 && c_now >= 0.0) {
      crossings.push_back(crossing_time(I, ix, x_sym, t_prev, t, ybuf));
    }
    c_prev = c_now;
    t_prev = t;
    while (observer && next_out <= t && next_out <= t_out_end * (1.0 + 1e-12)) {
      I.dense_output(next_out, 0, ybuf.data());
      observer(next_out, ybuf.data());
      next_out = opt.output_interval * static_cast<double>(++out_index + 1);
    }
    if (t >= next_check) {
      next_check = std::max(t + opt.check_interval, 1.05 * t);
      if (scaled_residual(model, y) < 1e-5) {
        FixedPoint fp = newton_fixed_point(model, y, 30);
        const double dist = fp.converged ? scaled_distance(fp.state, y, scale) : 1.0;
        if (fp.converged && fp.stable && dist < opt.settle_distance) {
          settled = true;
          settled_fp = fp;
        } else if (fp.converged && !fp.stable && dist < 1e-2) {
          // Lingering near an unstable fixed point (a frozen, slow escape):
          // check less often.
          next_check = std::max(next_check, 2.0 * t);
        }
      }
    }
    if ((oscillating || settled) && opt.stop_when_settled && t >= t_min) break;
  }
  res.t_end = t;
  res.final_state = y;
  res.steps = I.stats().steps;

  if (settled) {
    res.converged = true;
    res.regime = settled_fp.symmetric ? Regime::kSymmetric : Regime::kAsymmetric;
    if (!settled_fp.symmetric) res.fixed_points.push_back(settled_fp);
    res.period = res.amplitude = 0.0;
    res.note = "settled at a stable fixed point";
    return res;
  }
  if (oscillating || done_oscillating()) {
    res.converged = true;
    res.regime = Regime::kOscillating;
    res.note = "limit cycle: successive maxima, minima and periods repeat";
    return res;
  }
  // Not converged within the horizon: the best available verdict.
  unconverged_verdict(model, opt, y, t, crossings, step_limit, lead, res);
  return res;
}

}  // namespace gran
