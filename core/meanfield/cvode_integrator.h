// A thin, exception-safe wrapper of SUNDIALS CVODE (6.4) for small dense
// stiff systems: BDF, Newton iteration, dense SUNLinearSolver with a
// user-supplied (analytic) Jacobian, optional root finding. Every SUNDIALS
// handle is owned by an RAII type; every return flag is checked and a failure
// becomes std::runtime_error carrying the CVODE flag name and message.
#pragma once

#include <functional>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace gran {

/// Failure of a CVODE call: what was called, the flag, and CVODE's message.
class CvodeError : public std::runtime_error {
 public:
  CvodeError(const std::string& what, int flag) : std::runtime_error(what), flag_(flag) {}
  int flag() const { return flag_; }

 private:
  int flag_;
};

class CvodeIntegrator {
 public:
  /// ydot = f(t, y); return false when y is outside the domain (CVODE then
  /// retries with a smaller step: a recoverable failure).
  using RhsFn = std::function<bool(double t, const double* y, double* ydot)>;
  /// jac = df/dy, column-major, leading dimension = dimension. False as RhsFn.
  using JacFn = std::function<bool(double t, const double* y, double* jac)>;
  /// g = root functions of (t, y); CVODE locates their sign changes.
  using RootFn = std::function<void(double t, const double* y, double* g)>;

  struct Options {
    double rtol = 1e-8;
    std::vector<double> atol;  ///< one per component; empty: atol_all
    double atol_all = 1e-10;
    long max_steps = 1000000;  ///< per advance() call
    double max_step = 0.0;     ///< 0: unlimited
    bool positive = false;     ///< CVODE constraint y_i > 0 on every component
  };

  struct Stats {
    long steps = 0, rhs_evals = 0, jac_evals = 0, lin_setups = 0, error_test_fails = 0,
         nonlin_conv_fails = 0;
  };

  enum class Stop { kReachedTime, kRoot };

  /// Creates and initialises CVODE at (t0, y0). jac may be empty: then CVODE's
  /// internal difference-quotient dense Jacobian is used.
  CvodeIntegrator(int dimension, RhsFn f, JacFn jac, const Options& options, double t0,
                  const double* y0);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Restarts the integration at (t0, y0) keeping options and roots.
  void reset(double t0, const double* y0);
  /// Root functions (count > 0) with directions (+1 rising, -1 falling, 0 both;
  /// empty: both).
  void set_roots(int count, RootFn g, const std::vector<int>& directions = {});
  /// Integrates towards t_out; stops early at a root. Writes y(t) and t.
  Stop advance(double t_out, double* y, double* t);
  /// One internal step towards t_stop (never past it). Writes y(t) and t.
  void step(double t_stop, double* y, double* t);
  /// k-th derivative (k = 0: the state) of the interpolating polynomial at t,
  /// which must lie within the last step.
  void dense_output(double t, int k, double* out) const;
  /// Which roots fired at the last kRoot stop (+1/-1 direction, 0 not).
  std::vector<int> root_info() const;
  Stats stats() const;
  int dimension() const { return n_; }

 private:
  struct Handles;                // the SUNDIALS objects, defined in the .cpp
  friend struct CvodeCallbacks;  // the C callbacks, defined in the .cpp
  void check(int flag, const char* call) const;

  int n_ = 0;
  RhsFn f_;
  JacFn jac_;
  RootFn g_;
  int nroots_ = 0;
  std::unique_ptr<Handles> h_;
  std::string last_message_;
  std::exception_ptr pending_;  // exception thrown inside a callback
};

}  // namespace gran
