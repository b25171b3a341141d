// The mean-field model (core/mean_field.*): closed-form relaxation with held
// temperatures, conservation, the symmetric fixed point, the exact Jacobian
// against finite differences, eq. (RMF), the two exchange-energy forms, and
// validation by field name.
#include "core/meanfield/mean_field.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/meanfield/mean_field_analysis.h"

namespace gran {
namespace {

MeanFieldParams one_species_fixed(double Ta, double Tb, double tau_s) {
  MeanFieldParams p;
  p.species = {{"only", 100.0, 1.0}};
  p.tau_s = tau_s;
  p.fixed_temperatures = true;
  p.initial.n = {{80.0}, {20.0}};
  p.initial.T = {{Ta}, {Tb}};
  p.rtol = 1e-10;
  p.atol = 1e-12;
  return p;
}

TEST(MeanField, EqualHeldTemperaturesRelaxAtTwiceTheCrossingRate) {
  // T_s = m u_s^2/2 = 0.5, T = 0.5: e = exp(-1); n0 - n1 = 60 exp(-2 e t/tau_s).
  const double tau = 2.0;
  MeanFieldModel m(one_species_fixed(0.5, 0.5, tau));
  const auto states = integrate(m, m.initial_state(), {0.0, 1.0, 5.0, 20.0, 60.0});
  const double rate = 2.0 * std::exp(-1.0) / tau;
  for (double t : {0.0, 1.0, 5.0, 20.0, 60.0}) {
    static int k = 0;
    const auto& y = states[k++];
    const double diff = m.n(y.data(), 0, 0) - m.n(y.data(), 1, 0);
    // rtol 1e-10: the global error stays far below 1e-7 of the difference scale.
    EXPECT_NEAR(diff, 60.0 * std::exp(-rate * t), 1e-7 * 60.0) << "t = " << t;
  }
}

TEST(MeanField, UnequalHeldTemperaturesRelaxToDetailedBalanceAtTheSumRate) {
  // e0 = exp(-1), e1 = exp(-0.5); n0 -> N e1/(e0 + e1) at rate (e0 + e1)/tau_s.
  MeanFieldModel m(one_species_fixed(0.5, 1.0, 1.0));
  const double e0 = std::exp(-1.0), e1 = std::exp(-0.5);
  const double n_inf = 100.0 * e1 / (e0 + e1);
  const std::vector<double> times = {0.0, 0.7, 3.0, 10.0};
  const auto states = integrate(m, m.initial_state(), times);
  for (size_t k = 0; k < times.size(); ++k) {
    const double expect = n_inf + (80.0 - n_inf) * std::exp(-(e0 + e1) * times[k]);
    EXPECT_NEAR(m.n(states[k].data(), 0, 0), expect, 1e-7 * 100.0) << "t = " << times[k];
    EXPECT_NEAR(m.T(states[k].data(), 1, 0), 1.0, 1e-8);  // held
  }
}

TEST(MeanField, ConservesEachSpeciesCountToTheSolverTolerance) {
  MeanFieldParams p;  // mft_solut-B: oscillating, the hardest case for this
  p.R_MF = 12.0;
  MeanFieldModel m(p);
  std::vector<double> times;
  for (double t = 0.0; t <= 2000.0; t += 10.0) times.push_back(t);
  const auto states = integrate(m, m.initial_state(), times);
  for (const auto& y : states)
    for (int mu = 0; mu < 2; ++mu) {
      const double N = p.species[mu].count;
      // BDF preserves linear invariants up to the Newton tolerance and round-off;
      // rtol = 1e-8 bounds each step, so 1e-8 N is a strict bound.
      EXPECT_NEAR(m.n(y.data(), 0, mu) + m.n(y.data(), 1, mu), N, 1e-8 * N);
    }
}

TEST(MeanField, ThreeCompartmentsConserveCountsAndStayPositive) {
  MeanFieldParams p;
  p.compartments = 3;
  p.initial.asymmetry = 0.5;
  MeanFieldModel m(p);
  const auto states = integrate(m, m.initial_state(), {0.0, 100.0, 500.0});
  for (const auto& y : states) {
    for (double v : y) EXPECT_GT(v, 0.0);
    for (int mu = 0; mu < 2; ++mu) {
      double sum = 0.0;
      for (int a = 0; a < 3; ++a) sum += m.n(y.data(), a, mu);
      EXPECT_NEAR(sum, p.species[mu].count, 1e-8 * p.species[mu].count);
    }
  }
}

TEST(MeanField, NearlyEmptyCompartmentStaysWellDefined) {
  MeanFieldParams p;
  p.R_MF = 48.0;
  p.initial.n = {{70.0 - 1e-9, 20.0 - 1e-9}, {1e-9, 1e-9}};
  MeanFieldModel m(p);
  const auto states = integrate(m, m.initial_state(), {0.0, 1.0, 50.0, 1000.0});
  for (const auto& y : states)
    for (int i = 0; i < m.dimension(); ++i) {
      EXPECT_GT(y[i], 0.0);
      EXPECT_TRUE(std::isfinite(y[i]));
    }
}

TEST(MeanField, SymmetricStateIsAFixedPointForEveryParameterSetTried) {
  int tried = 0;
  for (double ratio : {1.0, 1.5, 3.0, 8.0, 20.0})
    for (double N2 : {5.0, 20.0, 60.0})
      for (double R : {0.5, 6.0, 48.0, 300.0})
        for (double r : {0.5, 0.85, 0.99})
          for (int K : {2, 3})
            for (auto ex : {ExchangeEnergy::kPrinted, ExchangeEnergy::kDerived}) {
              MeanFieldParams p;
              p.species[1].mass = ratio;
              p.species[1].count = N2;
              p.species[0].count = 90.0 - N2;
              p.R_MF = R;
              p.r = r;
              p.compartments = K;
              p.exchange = ex;
              MeanFieldModel m(p);
              const auto y = m.symmetric_state();
              // Newton stops at 1e-13 of the heating scale; exchange terms vanish
              // identically in the symmetric state.
              ASSERT_LT(scaled_residual(m, y), 1e-10)
                  << "m2/m1 " << ratio << " N2 " << N2 << " R " << R << " r " << r << " K " << K;
              ++tried;
            }
  EXPECT_EQ(tried, 5 * 3 * 4 * 3 * 2 * 2);
}

TEST(MeanField, JacobianMatchesCentralFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  for (auto ex : {ExchangeEnergy::kPrinted, ExchangeEnergy::kDerived})
    for (int K : {2, 3}) {
      MeanFieldParams p;
      p.compartments = K;
      p.exchange = ex;
      MeanFieldModel m(p);
      for (int trial = 0; trial < 5; ++trial) {
        std::vector<std::vector<double>> n(K, std::vector<double>(2)), T = n;
        for (int a = 0; a < K; ++a)
          for (int mu = 0; mu < 2; ++mu) {
            n[a][mu] = p.species[mu].count * u(rng);
            T[a][mu] = m.threshold_temperature(mu) * (0.1 + 2.0 * u(rng));
          }
        const auto y = m.pack(n, T);
        const int D = m.dimension();
        std::vector<double> J(D * D), fp(D), fm(D);
        ASSERT_TRUE(m.jacobian(y.data(), J.data()));
        for (int j = 0; j < D; ++j) {
          auto yp = y, ym = y;
          const double h = 1e-6 * std::fabs(y[j]);
          yp[j] += h;
          ym[j] -= h;
          m.rhs(yp.data(), fp.data());
          m.rhs(ym.data(), fm.data());
          double colmax = 0.0;
          for (int i = 0; i < D; ++i) colmax = std::max(colmax, std::fabs(J[j * D + i]));
          for (int i = 0; i < D; ++i) {
            const double fd = (fp[i] - fm[i]) / (2.0 * h);
            // Central differences: truncation O(h^2) ~ 1e-12 and round-off
            // ~ 1e-16 |f|/h ~ 1e-10 relative; 1e-6 of the column leaves margin.
            EXPECT_NEAR(J[j * D + i], fd, 1e-6 * colmax + 1e-12)
                << "d f_" << i << " / d y_" << j << " K " << K << " " << to_string(ex);
          }
        }
      }
    }
}

TEST(MeanField, EtaFollowsFromRMFAndBack) {
  MeanFieldParams p;
  p.R_MF = 12.0;
  const double eta = p.eta_value();
  // eq. (RMF) with T_mus/m_mu = u_s^2/2, N = 90, sigma/Lx = 1/27.
  const double expect = std::sqrt(0.5 * (1.0 - 0.85 * 0.85) * 90.0 * 90.0 / (27.0 * 27.0) / 12.0);
  EXPECT_NEAR(eta, expect, 1e-14);
  MeanFieldParams q = p;
  q.eta_given = true;
  q.eta = eta;
  EXPECT_NEAR(q.control_parameter(), 12.0, 1e-12);
}

TEST(MeanField, ExchangeCarriesTsPlusTDerivedAndTwiceThatPrinted) {
  // No collisions (sigma = 0), a tiny drive: dE_a/dt is the exchange term
  // -(c/tau_s)[n_a e_a (T_s + T_a) - n_b e_b (T_s + T_b)] + m eta^2 n_a with
  // c = 1 in the derived form and c = 2 as printed.
  for (auto ex : {ExchangeEnergy::kDerived, ExchangeEnergy::kPrinted}) {
    MeanFieldParams p;
    p.species = {{"only", 10.0, 2.0}};
    p.sigma = 0.0;
    p.eta_given = true;
    p.eta = 1e-3;
    p.exchange = ex;
    p.initial.n = {{7.0}, {3.0}};
    p.initial.T = {{0.8}, {1.5}};
    MeanFieldModel m(p);
    const auto y = m.initial_state();
    std::vector<double> f(m.dimension());
    ASSERT_TRUE(m.rhs(y.data(), f.data()));
    const double Ts = 1.0;  // m u_s^2 / 2
    const double oa = 7.0 * std::exp(-Ts / 0.8), ob = 3.0 * std::exp(-Ts / 1.5);
    const double c = ex == ExchangeEnergy::kDerived ? 1.0 : 2.0;
    const double expect = -c * (oa * (Ts + 0.8) - ob * (Ts + 1.5)) + 2.0 * 1e-6 * 7.0;
    EXPECT_NEAR(f[m.index_e(0, 0)], expect, 1e-12) << to_string(ex);
    // Exchange moves energy, never creates it: the total changes by the drive only.
    EXPECT_NEAR(f[m.index_e(0, 0)] + f[m.index_e(1, 0)], 2.0 * 1e-6 * 10.0, 1e-12);
  }
}

TEST(MeanField, RefusesAStateWithoutParticlesOrEnergy) {
  MeanFieldModel m{MeanFieldParams{}};
  auto y = m.symmetric_state();
  std::vector<double> f(m.dimension());
  y[m.index_n(1, 1)] = 0.0;
  EXPECT_FALSE(m.rhs(y.data(), f.data()));
  y[m.index_n(1, 1)] = -1.0;
  EXPECT_FALSE(m.rhs(y.data(), f.data()));
}

TEST(MeanField, ValidateNamesEveryBadField) {
  MeanFieldParams p;
  p.species[1].count = -3.0;
  p.species[0].mass = 0.0;
  p.r = 1.2;
  p.compartments = 1;
  p.initial.asymmetry = 2.0;
  const auto issues = p.validate();
  auto has = [&](const std::string& field) {
    for (const auto& i : issues)
      if (i.field == field) return true;
    return false;
  };
  EXPECT_TRUE(has("species.1.count"));
  EXPECT_TRUE(has("species.0.mass"));
  EXPECT_TRUE(has("r"));
  EXPECT_TRUE(has("compartments"));
  EXPECT_TRUE(has("initial.asymmetry"));
  MeanFieldParams e;
  e.eta_given = true;
  e.eta = -1.0;
  ASSERT_EQ(e.validate().size(), 1u);
  EXPECT_EQ(e.validate()[0].field, "eta");
  try {
    MeanFieldModel m(p);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("species.1.count"), std::string::npos);
  }
  MeanFieldParams ok;
  EXPECT_TRUE(ok.validate().empty());
}

TEST(MeanField, DefaultInitialStateIsTheDocumentedSmallAsymmetry) {
  MeanFieldModel m{MeanFieldParams{}};
  const auto y = m.initial_state();
  const auto s = m.symmetric_state();
  EXPECT_DOUBLE_EQ(m.n(y.data(), 0, 0), 0.505 * 70.0);
  EXPECT_DOUBLE_EQ(m.n(y.data(), 1, 1), 0.495 * 20.0);
  EXPECT_NEAR(m.T(y.data(), 0, 1), m.T(s.data(), 0, 1), 1e-12);
}

}  // namespace
}  // namespace gran
