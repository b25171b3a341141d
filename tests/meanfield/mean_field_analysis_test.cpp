// Regimes, fixed points and eigenvalues of the mean-field model with the
// documented convention (A = sigma u_s tau_s, Lx = 27 sigma, r = 0.85):
// the paper's mft_solut panels, the transient rule, the band at m2/m1 = 8,
// no oscillation at m2/m1 = 1.5, and the onset kinds.
#include "core/meanfield/mean_field_analysis.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gran {
namespace {

MeanFieldParams mft(double R, double mass_ratio = 8.0) {
  MeanFieldParams p;  // N1 = 70, N2 = 20, m2/m1 = 8 by default
  p.R_MF = R;
  p.species[1].mass = mass_ratio * p.species[0].mass;
  return p;
}

RegimeResult run(const MeanFieldParams& p, double t_max = 20000.0) {
  MeanFieldModel m(p);
  RegimeOptions o;
  o.t_max = t_max;
  return classify_run(m, o);
}

TEST(MeanFieldRegime, MftSolutPanelsAreSymmetricOscillatingLongerOscillatingAsymmetric) {
  // The paper's fig. mft_solut at its t range (4000 tau_s).
  const RegimeResult A = run(mft(6.0), 4000.0);
  const RegimeResult B = run(mft(12.0), 4000.0);
  const RegimeResult C = run(mft(24.0), 4000.0);
  const RegimeResult D = run(mft(48.0), 4000.0);
  EXPECT_EQ(A.regime, Regime::kSymmetric) << A.note;
  EXPECT_EQ(B.regime, Regime::kOscillating) << B.note;
  EXPECT_EQ(C.regime, Regime::kOscillating) << C.note;
  EXPECT_EQ(D.regime, Regime::kAsymmetric) << D.note;
  for (const auto* r : {&A, &B, &C, &D}) EXPECT_TRUE(r->converged) << r->note;
  EXPECT_GT(C.period, 2.0 * B.period);
  // Regression of the convention (docs/mean-field.md): 292 and 888 tau_s;
  // 2 % covers tolerance changes of the integrator, not a change of model.
  EXPECT_NEAR(B.period, 292.1, 0.02 * 292.1);
  EXPECT_NEAR(C.period, 888.2, 0.02 * 888.2);
  // B and C swing through most of the light population (the paper's panels).
  EXPECT_GT(B.amplitude, 20.0);
  EXPECT_GT(C.amplitude, 30.0);
}

TEST(MeanFieldRegime, SlowlyDampedSpiralIsAnApproachNotAnOscillation) {
  // R = 9.5: the symmetric state is a stable focus with Re(lambda) ~ -5e-4 and
  // period ~ 230 tau_s: each swing is ~10 % smaller than the last, for tens of
  // swings. The transient rule must call it symmetric.
  const MeanFieldParams p = mft(9.5);
  const FixedPoint s = symmetric_fixed_point(MeanFieldModel(p));
  ASSERT_LT(s.eigenvalues.front().real(), 0.0);
  ASSERT_GT(s.eigenvalues.front().real(), -2e-3);
  ASSERT_NE(s.eigenvalues.front().imag(), 0.0);
  const RegimeResult r = run(p);
  EXPECT_EQ(r.regime, Regime::kSymmetric) << r.note;
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.maxima_t.size(), 10u);  // it did swing many times on the way
}

TEST(MeanFieldRegime, NoOscillationAtMassRatioOnePointFiveOverARangeOfR) {
  for (double R : {0.5, 0.8, 1.0, 1.15, 1.3, 2.0, 4.0, 8.0, 16.0, 40.0}) {
    const RegimeResult r = run(mft(R, 1.5));
    EXPECT_NE(r.regime, Regime::kOscillating) << "R_MF = " << R << ": " << r.note;
  }
  // And both fixed-point regimes occur: a direct crossover.
  EXPECT_EQ(run(mft(0.8, 1.5)).regime, Regime::kSymmetric);
  EXPECT_EQ(run(mft(4.0, 1.5)).regime, Regime::kAsymmetric);
}

TEST(MeanFieldRegime, OscillatingBandBetweenSymmetricAndAsymmetricAtMassRatioEight) {
  std::vector<Regime> seq;
  int osc = 0;
  for (int k = 0; k < 16; ++k) {
    const double R = 4.0 * std::pow(60.0 / 4.0, k / 15.0);
    seq.push_back(run(mft(R)).regime);
    osc += seq.back() == Regime::kOscillating;
  }
  EXPECT_EQ(seq.front(), Regime::kSymmetric);
  EXPECT_EQ(seq.back(), Regime::kAsymmetric);
  EXPECT_GE(osc, 5);
  // One contiguous band: symmetric..., oscillating..., asymmetric...
  int phase = 0;
  for (Regime r : seq) {
    const int p = r == Regime::kSymmetric ? 0 : r == Regime::kOscillating ? 1 : 2;
    EXPECT_GE(p, phase) << "regimes out of order";
    phase = std::max(phase, p);
  }
}

TEST(MeanFieldRegime, PeriodLengthensTowardsTheAsymmetricBoundary) {
  double last = 0.0;
  for (double R : {11.0, 16.0, 22.0, 28.0}) {
    const RegimeResult r = run(mft(R));
    ASSERT_EQ(r.regime, Regime::kOscillating) << R;
    EXPECT_GT(r.period, last) << "R_MF = " << R;
    last = r.period;
  }
  EXPECT_GT(last, 1000.0);  // ~1400 tau_s at R = 28, diverging near R ~ 31.5
}

TEST(MeanFieldRegime, HopfOnsetAmplitudeVanishesAtFinitePeriod) {
  const RegimeResult near = run(mft(9.7));
  const RegimeResult mid = run(mft(10.5));
  const RegimeResult far = run(mft(12.0));
  ASSERT_EQ(near.regime, Regime::kOscillating) << near.note;
  EXPECT_LT(near.amplitude, mid.amplitude);
  EXPECT_LT(mid.amplitude, far.amplitude);
  EXPECT_LT(near.amplitude, 0.4 * far.amplitude);
  // Period at onset close to 2 pi / Im(lambda) of the symmetric state.
  const FixedPoint s = symmetric_fixed_point(MeanFieldModel(mft(9.7)));
  const double linear_period = 2.0 * M_PI / std::fabs(s.eigenvalues.front().imag());
  EXPECT_NEAR(near.period, linear_period, 0.1 * linear_period);
}

TEST(MeanFieldFixedPoint, SymmetricStateLosesStabilityThroughAComplexPairAtMassRatioEight) {
  const FixedPoint below = symmetric_fixed_point(MeanFieldModel(mft(9.0)));
  const FixedPoint above = symmetric_fixed_point(MeanFieldModel(mft(10.0)));
  EXPECT_TRUE(below.stable);
  EXPECT_FALSE(above.stable);
  EXPECT_NE(above.eigenvalues.front().imag(), 0.0);  // Hopf, not pitchfork
  EXPECT_TRUE(below.symmetric);
}

TEST(MeanFieldFixedPoint, SymmetricStateLosesStabilityThroughARealEigenvalueAtMassRatioOne) {
  const FixedPoint below = symmetric_fixed_point(MeanFieldModel(mft(1.0, 1.0)));
  const FixedPoint above = symmetric_fixed_point(MeanFieldModel(mft(1.3, 1.0)));
  EXPECT_TRUE(below.stable);
  EXPECT_FALSE(above.stable);
  EXPECT_EQ(above.eigenvalues.front().imag(), 0.0);  // pitchfork
}

TEST(MeanFieldFixedPoint, AsymmetricStateWhereARunSettlesIsStableAndHasAMirrorImage) {
  const MeanFieldParams p = mft(48.0);
  const MeanFieldModel m(p);
  const RegimeResult r = run(p);
  ASSERT_EQ(r.regime, Regime::kAsymmetric);
  ASSERT_EQ(r.fixed_points.size(), 2u);
  const FixedPoint& fp = r.fixed_points[1];
  EXPECT_TRUE(fp.converged);
  EXPECT_TRUE(fp.stable);
  EXPECT_FALSE(fp.symmetric);
  EXPECT_LT(fp.residual, 1e-9);
  // Swap the compartments: by symmetry also a fixed point, with the same eigenvalues.
  std::vector<std::vector<double>> n(2, std::vector<double>(2)), T = n;
  for (int a = 0; a < 2; ++a)
    for (int mu = 0; mu < 2; ++mu) {
      n[1 - a][mu] = m.n(fp.state.data(), a, mu);
      T[1 - a][mu] = m.T(fp.state.data(), a, mu);
    }
  const FixedPoint mirror = analyse_fixed_point(m, m.pack(n, T));
  EXPECT_LT(mirror.residual, 1e-9);
  ASSERT_EQ(mirror.eigenvalues.size(), fp.eigenvalues.size());
  for (size_t k = 0; k < fp.eigenvalues.size(); ++k)
    EXPECT_NEAR(std::abs(mirror.eigenvalues[k] - fp.eigenvalues[k]), 0.0,
                1e-8 * std::abs(fp.eigenvalues[k]) + 1e-12);
}

TEST(MeanFieldFixedPoint, NewtonReturnsToTheSymmetricStateFromANearbyGuess) {
  const MeanFieldModel m(mft(6.0));
  auto guess = m.symmetric_state();
  guess[m.index_n(0, 0)] += 0.3;
  guess[m.index_e(1, 1)] *= 1.05;
  const FixedPoint fp = newton_fixed_point(m, guess);
  ASSERT_TRUE(fp.converged);
  EXPECT_TRUE(fp.symmetric);
  EXPECT_TRUE(fp.stable);
}

TEST(MeanFieldFixedPoint, ReducedJacobianDropsTheConservationZeros) {
  const MeanFieldModel m(mft(6.0));
  const auto y = m.symmetric_state();
  const int D = m.dimension();
  std::vector<double> J(D * D);
  m.jacobian(y.data(), J.data());
  const Eigen::Map<Eigen::MatrixXd> full(J.data(), D, D);
  Eigen::EigenSolver<Eigen::MatrixXd> es(full);
  int zeros = 0;
  for (int i = 0; i < D; ++i) zeros += std::abs(es.eigenvalues()[i]) < 1e-10;
  EXPECT_EQ(zeros, 2);  // one per conserved count
  const FixedPoint fp = analyse_fixed_point(m, y);
  ASSERT_EQ(fp.eigenvalues.size(), static_cast<size_t>(D - 2));
  for (const auto& ev : fp.eigenvalues) EXPECT_GT(std::abs(ev), 1e-6);
}

TEST(MeanFieldRegime, ObserverSeesEveryOutputTimeUpToTheEnd) {
  const MeanFieldModel m(mft(6.0));
  RegimeOptions o;
  o.t_max = 100.0;
  o.output_interval = 10.0;
  std::vector<double> ts;
  const RegimeResult r = classify_run(m, o, [&](double t, const double*) { ts.push_back(t); });
  ASSERT_EQ(ts.size(), 11u);
  for (size_t k = 0; k < ts.size(); ++k) EXPECT_NEAR(ts[k], 10.0 * k, 1e-9);
  EXPECT_GE(r.t_end, 100.0);
}

}  // namespace
}  // namespace gran
