// CVODE wrapper against closed forms: exponential decay, a stiff linear
// system, dense output, root finding, and errors that carry CVODE's flag.
#include "core/meanfield/cvode_integrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace gran {
namespace {

CvodeIntegrator::Options tight() {
  CvodeIntegrator::Options o;
  o.rtol = 1e-10;
  o.atol_all = 1e-14;
  return o;
}

TEST(CvodeIntegrator, ExponentialDecayMatchesClosedForm) {
  const double k = 0.7;
  const double y0 = 2.0;
  CvodeIntegrator I(
      1, [k](double, const double* y, double* f) { f[0] = -k * y[0]; return true; },
      [k](double, const double*, double* J) { J[0] = -k; return true; }, tight(), 0.0, &y0);
  double y = 0.0, t = 0.0;
  for (double tout : {0.5, 1.0, 3.0, 10.0}) {
    I.advance(tout, &y, &t);
    EXPECT_DOUBLE_EQ(t, tout);
    // rtol 1e-10 per step; the global error over ~100 steps stays below 1e-8.
    EXPECT_NEAR(y, y0 * std::exp(-k * tout), 1e-8 * y0);
  }
}

TEST(CvodeIntegrator, StiffLinearSystemWithAnalyticJacobian) {
  // y1' = -1000 y1 + y2, y2' = -y2: y2 = e^-t, y1 = c e^-1000t + e^-t/999.
  auto f = [](double, const double* y, double* d) {
    d[0] = -1000.0 * y[0] + y[1];
    d[1] = -y[1];
    return true;
  };
  auto jac = [](double, const double*, double* J) {  // column-major
    J[0] = -1000.0; J[1] = 0.0; J[2] = 1.0; J[3] = -1.0;
    return true;
  };
  const double y0[2] = {1.0, 1.0};
  CvodeIntegrator::Options o;
  o.rtol = 1e-6;
  o.atol_all = 1e-12;
  CvodeIntegrator I(2, f, jac, o, 0.0, y0);
  double y[2], t;
  I.advance(5.0, y, &t);
  // rtol 1e-6: a global error of a few 1e-6 relative.
  EXPECT_NEAR(y[1], std::exp(-5.0), 2e-5 * std::exp(-5.0));
  EXPECT_NEAR(y[0], std::exp(-5.0) / 999.0, 2e-5 * std::exp(-5.0) / 999.0);
  // An explicit method needs h < 2/1000, i.e. 2500 steps; BDF is bound by accuracy only.
  EXPECT_LT(I.stats().steps, 500);
}

TEST(CvodeIntegrator, DenseOutputInterpolatesWithinTheStep) {
  const double y0 = 1.0;
  CvodeIntegrator I(
      1, [](double, const double* y, double* f) { f[0] = -y[0]; return true; }, {}, tight(), 0.0,
      &y0);
  double y, t;
  I.step(10.0, &y, &t);
  I.step(10.0, &y, &t);
  double mid = 0.0, slope = 0.0;
  const double tm = 0.5 * t;
  I.dense_output(t, 0, &mid);
  EXPECT_NEAR(mid, std::exp(-t), 1e-8);
  I.dense_output(t, 1, &slope);
  EXPECT_NEAR(slope, -std::exp(-t), 1e-6);
  EXPECT_THROW(I.dense_output(t + 100.0, 0, &mid), CvodeError);
  (void)tm;
}

TEST(CvodeIntegrator, FindsRootsOfASine) {
  // y = (sin t, cos t) as y1' = y2, y2' = -y1; roots of y1 at k pi.
  auto f = [](double, const double* y, double* d) { d[0] = y[1]; d[1] = -y[0]; return true; };
  const double y0[2] = {0.0, 1.0};
  CvodeIntegrator I(2, f, {}, tight(), 0.0, y0);
  I.set_roots(1, [](double, const double* y, double* g) { g[0] = y[0]; }, {-1});
  double y[2], t;
  ASSERT_EQ(I.advance(10.0, y, &t), CvodeIntegrator::Stop::kRoot);
  EXPECT_NEAR(t, M_PI, 1e-7);  // root located to the solver tolerance
  EXPECT_EQ(I.root_info()[0], -1);
  ASSERT_EQ(I.advance(10.0, y, &t), CvodeIntegrator::Stop::kRoot);
  EXPECT_NEAR(t, 3.0 * M_PI, 1e-7);
  EXPECT_EQ(I.advance(10.0, y, &t), CvodeIntegrator::Stop::kReachedTime);
}

TEST(CvodeIntegrator, RhsFailureBecomesAnErrorWithTheFlagName) {
  const double y0 = 1.0;
  CvodeIntegrator I(
      1, [](double, const double*, double*) { return false; }, {}, tight(), 0.0, &y0);
  double y, t;
  try {
    I.advance(1.0, &y, &t);
    FAIL() << "expected a CvodeError";
  } catch (const CvodeError& e) {
    EXPECT_NE(std::string(e.what()).find("CV_FIRST_RHSFUNC_ERR"), std::string::npos) << e.what();
    EXPECT_LT(e.flag(), 0);
  }
}

TEST(CvodeIntegrator, ExceptionInsideTheRhsIsRethrown) {
  const double y0 = 1.0;
  CvodeIntegrator I(
      1,
      [](double t, const double*, double* f) {
        if (t > 0.1) throw std::domain_error("model says no");
        f[0] = 0.0;
        return true;
      },
      {}, tight(), 0.0, &y0);
  double y, t;
  EXPECT_THROW(I.advance(1.0, &y, &t), std::domain_error);
}

TEST(CvodeIntegrator, PositivityConstraintKeepsADecayingSolutionPositive) {
  // y' = -50 y over a long span with loose tolerances would undershoot zero.
  CvodeIntegrator::Options o;
  o.rtol = 1e-3;
  o.atol_all = 1e-3;
  o.positive = true;
  const double y0 = 1.0;
  CvodeIntegrator I(
      1, [](double, const double* y, double* f) { f[0] = -50.0 * y[0]; return true; }, {}, o,
      0.0, &y0);
  double y = 1.0, t = 0.0;
  while (t < 20.0) {
    I.step(20.0, &y, &t);
    ASSERT_GT(y, 0.0) << "at t = " << t;
  }
}

TEST(CvodeIntegrator, RejectsBadArguments) {
  const double y0 = 1.0;
  auto f = [](double, const double*, double* d) { d[0] = 0; return true; };
  EXPECT_THROW(CvodeIntegrator(0, f, {}, {}, 0.0, &y0), std::invalid_argument);
  CvodeIntegrator::Options o;
  o.atol = {1.0, 2.0};
  EXPECT_THROW(CvodeIntegrator(1, f, {}, o, 0.0, &y0), std::invalid_argument);
  CvodeIntegrator::Options neg;
  neg.rtol = -1.0;
  EXPECT_THROW(CvodeIntegrator(1, f, {}, neg, 0.0, &y0), CvodeError);
}

}  // namespace
}  // namespace gran
