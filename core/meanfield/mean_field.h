// The mean-field model of Sections III and IV: occupation numbers n_{a,mu}
// and partial temperatures T_{a,mu} of S species in K compartments in a row
// (the paper: S = 2, K = 2). Units: time in tau_s, speed in u_s (both 1 by
// default), masses as given (only ratios matter), lengths in u_s tau_s.
//
// eq. (occupation), per barrier between compartments a and b:
//   dn_{a,mu}/dt = (1/tau_s)[n_{b,mu} e_{b,mu} - n_{a,mu} e_{a,mu}],
//   e_{a,mu} = exp(-T_mus/T_{a,mu}),  T_mus = m_mu u_s^2 / 2.
// eq. (energy), as printed, per barrier:
//   n_a dT_a/dt = -(2/tau_s)[n_a T_a e_a - n_b T_b e_b]
//                 -(1/tau_s)(n_a e_a - n_b e_b)(2 T_s - T_a)
// (the "derived" option, for a 2D Maxwellian whose crossing particles carry
// T_s + T each: n_a dT_a/dt = -(1/tau_s)[n_a e_a T_s - n_b e_b (T_s + T_b - T_a)]),
// plus, inside compartment a, for species mu (sum over nu != mu):
//   - gamma_mumu n_mu T_mu
//   - gamma_munu m_mu n_mu (T_mu/m_mu + T_nu/m_nu)
//   - kappa_munu m_mu n_mu (T_mu - T_nu)/(m_mu + m_nu)
//   + m_mu eta^2 n_mu,
//   gamma_munu = (1 - r^2) sigma mu_numu^2 (n_nu/A) sqrt(2T_mu/m_mu + 2T_nu/m_nu),
//   kappa_munu = 2 (1 + r) sigma mu_numu^2 (n_nu/A) sqrt(...),
//   mu_numu = m_nu/(m_nu + m_mu).
// eq. (RMF): R_MF = T_mus/(m_mu eta^2 tau_s)(1 - r^2) N^2 sigma^2/Lx^2, so
//   eta^2 = u_s^2 (1 - r^2) N^2 sigma^2 / (2 tau_s R_MF Lx^2).
//
// State: y = (n_{a,mu}, E_{a,mu} = n_{a,mu} T_{a,mu}); integrating the energy
// E instead of T removes the 1/n of the energy equation, so the state stays
// well defined as an occupation tends to zero: dE/dt = n dT/dt + T dn/dt where
// n dT/dt is the printed right-hand side (no division by n). T = E/n is formed
// only where n > 0 and E > 0; a state outside that is refused (the integrator
// then retries with a smaller step), never clamped.
#pragma once

#include <string>
#include <vector>

#include "core/edmd/config.h"

namespace gran {

/// Which energy carried by crossing particles the energy equation uses.
enum class ExchangeEnergy {
  kPrinted,  ///< eq. (energy) exactly as printed in the paper (default)
  kDerived,  ///< 2D Maxwellian: each crossing particle carries T_s + T
};
const char* to_string(ExchangeEnergy kind);

struct MeanFieldSpecies {
  std::string name = "light";
  double count = 70.0;  ///< N_mu, the total over all compartments (real: mean field)
  double mass = 1.0;    ///< m_mu; only mass ratios matter
};

/// The initial state. Empty n uses the asymmetry rule, empty T the
/// temperatures of the symmetric fixed point.
struct MeanFieldInitial {
  /// Compartment 0 holds (1 + asymmetry) N_mu/K of each species, the last one
  /// (1 - asymmetry) N_mu/K, the others N_mu/K (K = 2: 0.505 N and 0.495 N).
  double asymmetry = 0.01;
  std::vector<std::vector<double>> n;  ///< [compartment][species], or empty
  std::vector<std::vector<double>> T;  ///< [compartment][species], or empty
};

/// Parameters of the model with the documented convention as defaults
/// (docs/mean-field.md): the mft_solut set at R_MF = 12.
struct MeanFieldParams {
  std::vector<MeanFieldSpecies> species = {{"light", 70.0, 1.0}, {"heavy", 20.0, 8.0}};
  int compartments = 2;  ///< K >= 2, in a row
  double r = 0.85;       ///< restitution, in (0, 1]
  double tau_s = 1.0;    ///< crossing time
  double u_s = 1.0;      ///< threshold speed
  // The convention of docs/mean-field.md: A = sigma u_s tau_s (one collision
  // partner per compartment meets a particle at the threshold speed once per
  // tau_s) and Lx = 27 sigma, so sigma itself drops out of the model.
  double sigma = 1.0;    ///< disk diameter, units u_s tau_s
  double area = 1.0;     ///< A, area of one compartment, units (u_s tau_s)^2
  double Lx = 27.0;      ///< whole box width of eq. (RMF), units u_s tau_s
  double R_MF = 12.0;    ///< control parameter, used when eta <= 0 is not given
  double eta = 0.0;      ///< drive intensity; used instead of R_MF when eta_given
  bool eta_given = false;
  ExchangeEnergy exchange = ExchangeEnergy::kPrinted;
  /// Hold every T at its initial value (only eq. (occupation) evolves): the
  /// closed-form test case.
  bool fixed_temperatures = false;
  MeanFieldInitial initial;
  double t_end = 4000.0;         ///< units tau_s
  double output_interval = 1.0;  ///< units tau_s
  double rtol = 1e-8;            ///< CVODE relative tolerance
  /// CVODE absolute tolerance, scaled by N_mu (n rows) and N_mu T_mus (E rows).
  /// Tiny so that a nearly empty compartment (n ~ 1e-9 and less) keeps a
  /// resolved T = E/n; larger values let E/n of such states go noisy and the
  /// steps collapse.
  double atol = 1e-16;

  /// Every problem with these parameters; empty when the model can be built.
  std::vector<ConfigIssue> validate() const;
  double total_count() const;
  /// eta: the given one, or from R_MF by eq. (RMF).
  double eta_value() const;
  /// R_MF: the given one, or from eta by eq. (RMF).
  double control_parameter() const;
};

/// The right-hand side of the model on the packed state
/// y = (n_{a,mu} at a*S + mu, E_{a,mu} at K*S + a*S + mu).
class MeanFieldModel {
 public:
  /// Throws std::invalid_argument listing every issue of params.validate().
  explicit MeanFieldModel(const MeanFieldParams& params);

  const MeanFieldParams& params() const { return params_; }
  int species() const { return S_; }
  int compartments() const { return K_; }
  int dimension() const { return 2 * K_ * S_; }
  int index_n(int a, int mu) const { return a * S_ + mu; }
  int index_e(int a, int mu) const { return K_ * S_ + a * S_ + mu; }
  double eta() const { return eta_; }
  double threshold_temperature(int mu) const { return Ts_[mu]; }

  /// ydot = f(y). False (ydot untouched in part) when some n or E is not > 0.
  bool rhs(const double* y, double* ydot) const;
  /// Dense Jacobian df/dy, column-major with leading dimension dimension(),
  /// exact (forward-mode derivatives of the same code as rhs). False as rhs.
  bool jacobian(const double* y, double* jac) const;

  /// The symmetric fixed point: n = N_mu/K, T solving the collisional
  /// balance (Newton). Throws std::runtime_error when it does not converge.
  std::vector<double> symmetric_state() const;
  /// The initial state of params.initial.
  std::vector<double> initial_state() const;

  /// Packs per-compartment n and T into a state.
  std::vector<double> pack(const std::vector<std::vector<double>>& n,
                           const std::vector<std::vector<double>>& T) const;
  double n(const double* y, int a, int mu) const { return y[index_n(a, mu)]; }
  double T(const double* y, int a, int mu) const {
    return y[index_e(a, mu)] / y[index_n(a, mu)];
  }

  template <class Scalar>
  bool evaluate(const Scalar* y, Scalar* ydot) const;

 private:
  MeanFieldParams params_;
  int S_ = 2;
  int K_ = 2;
  double eta_ = 0.0;
  std::vector<double> Ts_;    // T_mus
  std::vector<double> mass_;  // m_mu
  std::vector<double> pair_;  // [mu*S+nu]: sigma mu_numu^2 / A
};

}  // namespace gran
