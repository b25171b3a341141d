#include "core/meanfield/mean_field.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

#include "core/meanfield/cvode_integrator.h"
#include "core/util/format.h"

namespace gran {
namespace {

// A forward-mode dual number: value and one directional derivative. The
// Jacobian is df/dy e_j for each column j, computed by the same template code
// as the right-hand side, so it is exact and cannot drift from f.
struct Dual {
  double v = 0.0;
  double d = 0.0;
  Dual() = default;
  Dual(double value) : v(value) {}  // NOLINT: implicit from constants
  Dual(double value, double deriv) : v(value), d(deriv) {}
};
inline Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
inline Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
inline Dual operator-(Dual a) { return {-a.v, -a.d}; }
inline Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
inline Dual operator/(Dual a, Dual b) {
  return {a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)};
}
inline Dual& operator+=(Dual& a, Dual b) { return a = a + b; }
inline Dual& operator-=(Dual& a, Dual b) { return a = a - b; }
inline Dual exp(Dual a) {
  const double e = std::exp(a.v);
  return {e, e * a.d};
}
inline Dual sqrt(Dual a) {
  const double s = std::sqrt(a.v);
  return {s, a.d / (2.0 * s)};
}
inline double value(double x) { return x; }
inline double value(Dual x) { return x.v; }

}  // namespace

const char* to_string(ExchangeEnergy kind) {
  switch (kind) {
    case ExchangeEnergy::kPrinted:
      return "printed";
    case ExchangeEnergy::kDerived:
      return "derived";
  }
  return "?";
}

double MeanFieldParams::total_count() const {
  double n = 0.0;
  for (const auto& s : species) n += s.count;
  return n;
}

double MeanFieldParams::eta_value() const {
  if (eta_given) return eta;
  const double N = total_count();
  const double eta2 = u_s * u_s * (1.0 - r * r) * N * N * sigma * sigma /
                      (2.0 * tau_s * R_MF * Lx * Lx);
  return std::sqrt(eta2);
}

double MeanFieldParams::control_parameter() const {
  if (!eta_given) return R_MF;
  const double N = total_count();
  return u_s * u_s / (2.0 * eta * eta * tau_s) * (1.0 - r * r) * N * N * sigma * sigma /
         (Lx * Lx);
}

std::vector<ConfigIssue> MeanFieldParams::validate() const {
  std::vector<ConfigIssue> out;
  auto bad = [&](std::string field, double v, std::string allowed) {
    out.push_back({std::move(field), shortest(v), std::move(allowed)});
  };
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (species.empty()) out.push_back({"species", "[]", "at least one species"});
  for (size_t i = 0; i < species.size(); ++i) {
    const std::string p = "species." + std::to_string(i);
    if (!(std::isfinite(species[i].count) && species[i].count > 0.0))
      bad(p + ".count", species[i].count, "> 0 (a finite number of particles)");
    if (!finite_pos(species[i].mass)) bad(p + ".mass", species[i].mass, "> 0");
  }
  if (compartments < 2 || compartments > 64)
    out.push_back({"compartments", std::to_string(compartments), "an integer in [2, 64]"});
  if (!(r > 0.0 && r <= 1.0)) bad("r", r, "in (0, 1]");
  if (!finite_pos(tau_s)) bad("tau_s", tau_s, "> 0");
  if (!finite_pos(u_s)) bad("u_s", u_s, "> 0");
  if (!(std::isfinite(sigma) && sigma >= 0.0)) bad("sigma", sigma, ">= 0");
  if (!finite_pos(area)) bad("area", area, "> 0");
  if (!finite_pos(Lx)) bad("Lx", Lx, "> 0");
  if (eta_given) {
    if (!finite_pos(eta)) bad("eta", eta, "> 0");
  } else {
    if (!finite_pos(R_MF)) bad("R_MF", R_MF, "> 0");
    if (r == 1.0) bad("r", r, "< 1 when the drive is given by R_MF (eta follows from (1 - r^2)); give eta instead");
    if (sigma == 0.0) bad("sigma", sigma, "> 0 when the drive is given by R_MF; give eta instead");
  }
  if (!(std::isfinite(initial.asymmetry) && std::fabs(initial.asymmetry) < 1.0))
    bad("initial.asymmetry", initial.asymmetry, "in (-1, 1)");
  auto check_table = [&](const std::vector<std::vector<double>>& t, const char* name) {
    if (t.empty()) return;
    const std::string p = std::string("initial.") + name;
    if (static_cast<int>(t.size()) != compartments) {
      out.push_back({p, std::to_string(t.size()) + " rows",
                     "one row per compartment (" + std::to_string(compartments) + ")"});
      return;
    }
    for (size_t a = 0; a < t.size(); ++a) {
      if (t[a].size() != species.size()) {
        out.push_back({p + "." + std::to_string(a), std::to_string(t[a].size()) + " entries",
                       "one entry per species (" + std::to_string(species.size()) + ")"});
        continue;
      }
      for (size_t mu = 0; mu < t[a].size(); ++mu)
        if (!finite_pos(t[a][mu]))
          bad(p + "." + std::to_string(a) + "." + std::to_string(mu), t[a][mu], "> 0");
    }
  };
  check_table(initial.n, "n");
  check_table(initial.T, "T");
  if (!initial.n.empty() && static_cast<int>(initial.n.size()) == compartments) {
    for (size_t mu = 0; mu < species.size(); ++mu) {
      double sum = 0.0;
      bool shaped = true;
      for (const auto& row : initial.n) {
        if (row.size() != species.size()) shaped = false;
        else sum += row[mu];
      }
      if (shaped && std::fabs(sum - species[mu].count) > 1e-9 * species[mu].count)
        bad("initial.n", sum,
            "rows summing to species." + std::to_string(mu) + ".count = " +
                shortest(species[mu].count) + " for each species");
    }
  }
  if (fixed_temperatures && initial.T.empty())
    out.push_back({"initial.T", "[]", "given when fixed_temperatures is true (the held temperatures)"});
  if (sigma == 0.0 && !fixed_temperatures && initial.T.empty())
    bad("sigma", sigma,
        "> 0 unless initial.T is given: without collisions there is no symmetric "
        "fixed point to start from");
  if (!finite_pos(t_end)) bad("t_end", t_end, "> 0");
  if (!finite_pos(output_interval)) bad("output_interval", output_interval, "> 0");
  if (!(rtol >= 1e-14 && rtol <= 1e-2)) bad("rtol", rtol, "in [1e-14, 1e-2]");
  // Sane ranges (docs/mean-field.md): beyond them the integration is
  // meaningless or never ends.
  auto range = [&](const std::string& field, double v, double lo, double hi) {
    if (std::isfinite(v) && v > 0.0 && (v < lo || v > hi))
      bad(field, v, "in [" + shortest(lo) + ", " + shortest(hi) + "]");
  };
  for (size_t i = 0; i < species.size(); ++i) {
    const std::string p = "species." + std::to_string(i);
    range(p + ".count", species[i].count, 1e-6, 1e9);
    range(p + ".mass", species[i].mass, 1e-12, 1e12);
  }
  range("tau_s", tau_s, 1e-12, 1e12);
  range("u_s", u_s, 1e-12, 1e12);
  range("sigma", sigma, 1e-12, 1e12);
  range("area", area, 1e-12, 1e24);
  range("Lx", Lx, 1e-12, 1e12);
  if (eta_given) range("eta", eta, 1e-12, 1e12);
  else range("R_MF", R_MF, 1e-9, 1e9);
  range("t_end", t_end, 1e-9, 1e12);
  range("output_interval", output_interval, 1e-9, 1e12);
  if (!(atol > 0.0 && atol <= 1e-2)) bad("atol", atol, "in (0, 1e-2]");
  return out;
}

MeanFieldModel::MeanFieldModel(const MeanFieldParams& params) : params_(params) {
  const auto issues = params_.validate();
  if (!issues.empty()) throw ConfigError(issues, "mean-field parameters");
  S_ = static_cast<int>(params_.species.size());
  K_ = params_.compartments;
  eta_ = params_.eta_value();
  for (const auto& s : params_.species) {
    mass_.push_back(s.mass);
    Ts_.push_back(0.5 * s.mass * params_.u_s * params_.u_s);
  }
  pair_.resize(S_ * S_);
  for (int mu = 0; mu < S_; ++mu)
    for (int nu = 0; nu < S_; ++nu) {
      const double m_numu = mass_[nu] / (mass_[nu] + mass_[mu]);
      pair_[mu * S_ + nu] = params_.sigma * m_numu * m_numu / params_.area;
    }
}

template <class Scalar>
bool MeanFieldModel::evaluate(const Scalar* y, Scalar* ydot) const {
  using std::exp;
  using std::sqrt;
  const int S = S_, K = K_;
  const double inv_tau = 1.0 / params_.tau_s;
  const double r = params_.r;
  const double c_gamma = 1.0 - r * r;
  const double c_kappa = 2.0 * (1.0 + r);
  const double eta2 = eta_ * eta_;
  const bool printed = params_.exchange == ExchangeEnergy::kPrinted;
  // Small fixed-capacity scratch: K <= 64 and S is small in practice; fall back
  // to the heap only when S*K is large.
  constexpr int kStack = 64;
  Scalar Tbuf[kStack], ebuf[kStack];
  std::vector<Scalar> Theap, eheap;
  Scalar* T = Tbuf;
  Scalar* e = ebuf;
  if (S * K > kStack) {
    Theap.resize(S * K);
    eheap.resize(S * K);
    T = Theap.data();
    e = eheap.data();
  }
  for (int i = 0; i < S * K; ++i) {
    const double nv = value(y[i]), ev = value(y[K * S + i]);
    if (!(nv > 0.0) || !(ev > 0.0) || !std::isfinite(nv) || !std::isfinite(ev)) return false;
    T[i] = y[K * S + i] / y[i];
    e[i] = exp(-Scalar(Ts_[i % S]) / T[i]);
  }
  for (int a = 0; a < K; ++a) {
    for (int mu = 0; mu < S; ++mu) {
      const int i = a * S + mu;
      const Scalar& na = y[i];
      const Scalar& Ta = T[i];
      const double Ts = Ts_[mu];
      const double m = mass_[mu];
      Scalar dn = 0.0;
      Scalar ndT = 0.0;  // n dT/dt
      for (int b = a - 1; b <= a + 1; b += 2) {
        if (b < 0 || b >= K) continue;
        const int j = b * S + mu;
        const Scalar out = na * e[i];
        const Scalar in = y[j] * e[j];
        dn += (in - out) * inv_tau;
        if (printed) {
          ndT -= 2.0 * inv_tau * (out * Ta - in * T[j]);
          ndT -= inv_tau * (out - in) * (2.0 * Ts - Ta);
        } else {
          ndT -= inv_tau * (out * Ts - in * (Ts + T[j] - Ta));
        }
      }
      if (!params_.fixed_temperatures) {
        // Collisions inside compartment a.
        for (int nu = 0; nu < S; ++nu) {
          const int k = a * S + nu;
          const Scalar g = sqrt(2.0 * Ta / m + 2.0 * T[k] / mass_[nu]);
          const Scalar base = pair_[mu * S + nu] * y[k] * g;  // sigma mu^2 n_nu/A sqrt()
          if (nu == mu) {
            ndT -= c_gamma * base * na * Ta;
          } else {
            ndT -= c_gamma * base * m * na * (Ta / m + T[k] / mass_[nu]);
            ndT -= c_kappa * base * m * na * (Ta - T[k]) / (m + mass_[nu]);
          }
        }
        ndT += m * eta2 * na;
        ydot[i] = dn;
        ydot[K * S + i] = ndT + Ta * dn;
      } else {
        ydot[i] = dn;
        ydot[K * S + i] = Ta * dn;  // keeps E/n = T constant
      }
    }
  }
  return true;
}

template bool MeanFieldModel::evaluate<double>(const double*, double*) const;

bool MeanFieldModel::rhs(const double* y, double* ydot) const { return evaluate(y, ydot); }

bool MeanFieldModel::jacobian(const double* y, double* jac) const {
  const int D = dimension();
  std::vector<Dual> yd(D), fd(D);
  for (int i = 0; i < D; ++i) yd[i] = Dual(y[i]);
  for (int j = 0; j < D; ++j) {
    yd[j].d = 1.0;
    if (!evaluate(yd.data(), fd.data())) return false;
    for (int i = 0; i < D; ++i) jac[j * D + i] = fd[i].d;
    yd[j].d = 0.0;
  }
  return true;
}

std::vector<double> MeanFieldModel::pack(const std::vector<std::vector<double>>& n,
                                         const std::vector<std::vector<double>>& T) const {
  std::vector<double> y(dimension());
  for (int a = 0; a < K_; ++a)
    for (int mu = 0; mu < S_; ++mu) {
      y[index_n(a, mu)] = n[a][mu];
      y[index_e(a, mu)] = n[a][mu] * T[a][mu];
    }
  return y;
}

std::vector<double> MeanFieldModel::symmetric_state() const {
  // In the symmetric state every exchange term vanishes identically, so only
  // the collisional balance fixes the temperatures: S equations in S unknowns,
  // solved by damped Newton in u = log T (keeps T > 0).
  std::vector<std::vector<double>> n(K_, std::vector<double>(S_)), T = n;
  double ntot = 0.0;
  for (int mu = 0; mu < S_; ++mu) ntot += params_.species[mu].count / K_;
  std::vector<double> u(S_);
  for (int mu = 0; mu < S_; ++mu) {
    for (int a = 0; a < K_; ++a) n[a][mu] = params_.species[mu].count / K_;
    // One-species balance gamma T = m eta^2 with all particles of mass m:
    // T = m (2 eta^2 A / ((1 - r^2) sigma n))^(2/3).
    const double cg = std::max(1.0 - params_.r * params_.r, 1e-3);
    const double T0 = params_.sigma > 0.0
                          ? mass_[mu] * std::cbrt(std::pow(2.0 * eta_ * eta_ * params_.area /
                                                               (cg * params_.sigma * ntot),
                                                           2.0))
                          : Ts_[mu];
    u[mu] = std::log(T0);
  }
  if (params_.fixed_temperatures || params_.sigma == 0.0) {
    if (!params_.initial.T.empty()) {
      for (int a = 0; a < K_; ++a)
        for (int mu = 0; mu < S_; ++mu) T[a][mu] = params_.initial.T[0][mu];
      return pack(n, T);
    }
  }
  // Residual: the energy rate of compartment 0, scaled by m eta^2 n (the heating).
  auto residual = [&](const std::vector<double>& uu, std::vector<Dual>* out, int dir) {
    std::vector<Dual> y(dimension()), f(dimension());
    for (int a = 0; a < K_; ++a)
      for (int mu = 0; mu < S_; ++mu) {
        const Dual Tm = exp(Dual(uu[mu], mu == dir ? 1.0 : 0.0));
        y[index_n(a, mu)] = Dual(n[a][mu]);
        y[index_e(a, mu)] = Dual(n[a][mu]) * Tm;
      }
    if (!evaluate(y.data(), f.data())) return false;
    for (int mu = 0; mu < S_; ++mu) {
      const double scale = mass_[mu] * eta_ * eta_ * n[0][mu];
      (*out)[mu] = f[index_e(0, mu)] / Dual(scale);
    }
    return true;
  };
  std::vector<Dual> F(S_);
  Eigen::MatrixXd J(S_, S_);
  Eigen::VectorXd Fv(S_);
  // Damped Newton; returns true when |F| < 1e-11 (relative to the heating;
  // the round-off floor of the cancelling terms is ~1e-13 at large T).
  auto newton = [&](std::vector<double>& uu) {
    for (int it = 0; it < 100; ++it) {
      for (int j = 0; j < S_; ++j) {
        if (!residual(uu, &F, j)) return false;
        for (int i = 0; i < S_; ++i) J(i, j) = F[i].d;
      }
      for (int i = 0; i < S_; ++i) Fv[i] = F[i].v;
      const double norm = Fv.norm();
      if (norm < 1e-11) return true;
      Eigen::VectorXd du = J.fullPivLu().solve(-Fv);
      if (!du.allFinite()) return false;
      // Backtracking on |F|, with steps in log T capped at 1 (a factor e).
      double lam = std::min(1.0, 1.0 / std::max(1e-300, du.cwiseAbs().maxCoeff()));
      bool accepted = false;
      for (int k = 0; k < 40; ++k, lam *= 0.5) {
        std::vector<double> trial(uu);
        for (int i = 0; i < S_; ++i) trial[i] += lam * du[i];
        if (!residual(trial, &F, -1)) continue;
        double tn = 0.0;
        for (int i = 0; i < S_; ++i) tn += F[i].v * F[i].v;
        if (std::sqrt(tn) < norm) {
          uu = trial;
          accepted = true;
          break;
        }
      }
      if (!accepted) return false;
    }
    return false;
  };
  if (!newton(u)) {
    // Newton from the one-species guess can stall (e.g. r near 1, where the
    // kappa terms dominate): relax the temperatures in time within the
    // symmetric subspace (exchange vanishes there, dT/dt = rate/n) with CVODE,
    // then polish with Newton.
    std::vector<double> T0(S_);
    for (int mu = 0; mu < S_; ++mu) T0[mu] = std::exp(u[mu]);
    std::vector<double> ys(dimension()), fs(dimension());
    auto rate = [&](double, const double* Tm, double* dT) {
      for (int a = 0; a < K_; ++a)
        for (int mu = 0; mu < S_; ++mu) {
          ys[index_n(a, mu)] = n[a][mu];
          ys[index_e(a, mu)] = n[a][mu] * Tm[mu];
        }
      if (!evaluate(ys.data(), fs.data())) return false;
      for (int mu = 0; mu < S_; ++mu) dT[mu] = fs[index_e(0, mu)] / n[0][mu];
      return true;
    };
    CvodeIntegrator::Options o;
    o.rtol = 1e-8;
    o.atol_all = 1e-14;
    o.positive = true;
    CvodeIntegrator I(S_, rate, {}, o, 0.0, T0.data());
    double t = 0.0, horizon = 1.0;
    // The collisional relaxation time is ~1/(sigma n sqrt(T/m)/A); march in
    // growing spans until Newton converges from where the relaxation stands.
    for (int k = 0; k < 60; ++k, horizon *= 2.0) {
      I.advance(horizon, T0.data(), &t);
      for (int mu = 0; mu < S_; ++mu) u[mu] = std::log(T0[mu]);
      if (newton(u)) break;
      if (k == 59)
        throw std::runtime_error(
            "symmetric state: no steady temperatures (Newton and time relaxation failed)");
    }
  }
  for (int a = 0; a < K_; ++a)
    for (int mu = 0; mu < S_; ++mu) T[a][mu] = std::exp(u[mu]);
  return pack(n, T);
}

std::vector<double> MeanFieldModel::initial_state() const {
  const auto& init = params_.initial;
  std::vector<std::vector<double>> n(K_, std::vector<double>(S_)), T = n;
  if (!init.n.empty()) {
    n = init.n;
  } else {
    for (int a = 0; a < K_; ++a)
      for (int mu = 0; mu < S_; ++mu) {
        double f = 1.0;
        if (a == 0) f += init.asymmetry;
        if (a == K_ - 1) f -= init.asymmetry;
        n[a][mu] = f * params_.species[mu].count / K_;
      }
  }
  if (!init.T.empty()) {
    T = init.T;
  } else {
    const auto sym = symmetric_state();
    for (int a = 0; a < K_; ++a)
      for (int mu = 0; mu < S_; ++mu) T[a][mu] = sym[index_e(0, mu)] / sym[index_n(0, mu)];
  }
  return pack(n, T);
}

}  // namespace gran
