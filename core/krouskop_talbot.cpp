#include "core/krouskop_talbot.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace gran {

const char* to_string(KTConvention convention) {
  switch (convention) {
    case KTConvention::kPrinted: return "printed";
    case KTConvention::kPerCollision: return "per_collision";
  }
  return "?";
}

double krouskop_talbot_dE(double m_m, double m_n, double T_m, double T_n, double r,
                          KTConvention convention) {
  if (!(m_m > 0.0) || !(m_n > 0.0))
    throw std::invalid_argument("Krouskop-Talbot: masses " + std::to_string(m_m) + ", " +
                                std::to_string(m_n) + ": must be > 0");
  if (!(T_m >= 0.0) || !(T_n >= 0.0))
    throw std::invalid_argument("Krouskop-Talbot: temperatures " + std::to_string(T_m) + ", " +
                                std::to_string(T_n) + ": must be >= 0");
  if (!(r >= 0.0 && r <= 1.0))
    throw std::invalid_argument("Krouskop-Talbot: r = " + std::to_string(r) +
                                ": must be in [0, 1]");
  const double bracket =
      (1.0 + r) * (T_n * m_m + T_m * m_n) / (m_m * (m_m + m_n)) - 2.0 * T_m / m_m;
  if (convention == KTConvention::kPrinted) {
    const double mu_mn = m_m / (m_m + m_n);
    return mu_mn * (1.0 + r) / (2.0 * std::sqrt(2.0)) * bracket;
  }
  const double reduced = m_m * m_n / (m_m + m_n);
  return reduced * (1.0 + r) * bracket;
}

KTBalance krouskop_talbot_balance(double m1, double m2, double T1, double T2, double M11,
                                  double M12, double M22, double r, KTConvention convention) {
  if (!(M11 >= 0.0 && M12 >= 0.0 && M22 >= 0.0))
    throw std::invalid_argument("Krouskop-Talbot: collision frequencies must be >= 0");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  KTBalance b;
  b.dE11 = krouskop_talbot_dE(m1, m1, T1, T1, r, convention);
  b.dE12 = krouskop_talbot_dE(m1, m2, T1, T2, r, convention);
  b.dE21 = krouskop_talbot_dE(m2, m1, T2, T1, r, convention);
  b.dE22 = krouskop_talbot_dE(m2, m2, T2, T2, r, convention);
  b.dK1 = M11 + M12 > 0.0 ? (b.dE11 * M11 + b.dE12 * M12) / (M11 + M12) : nan;
  b.dK2 = M22 + M12 > 0.0 ? (b.dE21 * M12 + b.dE22 * M22) / (M22 + M12) : nan;
  return b;
}

std::vector<KTBin> bin_by_light_count(const std::vector<FullCompartmentSample>& samples, double m1,
                                      double m2, double r, KTConvention convention) {
  struct Acc {
    int n = 0;
    double dur = 0.0, t1 = 0.0, t1dur = 0.0, t2 = 0.0, m11 = 0.0, m12 = 0.0, m22 = 0.0;
  };
  std::map<int, Acc> acc;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const FullCompartmentSample& s = samples[i];
    const std::string where = "full-compartment sample " + std::to_string(i) + ": ";
    if (s.light < 0)
      throw std::invalid_argument(where + "light = " + std::to_string(s.light) + ", must be >= 0");
    if (!(s.duration > 0.0))
      throw std::invalid_argument(where + "duration = " + std::to_string(s.duration) +
                                  ", must be > 0");
    if (!(s.T2 >= 0.0) || (s.light > 0 && !(s.T1 >= 0.0)))
      throw std::invalid_argument(where + "temperatures must be finite and >= 0");
    if (!(s.M11 >= 0.0 && s.M12 >= 0.0 && s.M22 >= 0.0))
      throw std::invalid_argument(where + "collision counts must be >= 0");
    Acc& a = acc[s.light];
    ++a.n;
    a.dur += s.duration;
    if (s.light > 0) {
      a.t1 += s.T1 * s.duration;
      a.t1dur += s.duration;
    }
    a.t2 += s.T2 * s.duration;
    a.m11 += s.M11;
    a.m12 += s.M12;
    a.m22 += s.M22;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<KTBin> out;
  for (const auto& [light, a] : acc) {
    KTBin b;
    b.light = light;
    b.samples = a.n;
    b.duration = a.dur;
    b.T1 = a.t1dur > 0.0 ? a.t1 / a.t1dur : nan;
    b.T2 = a.t2 / a.dur;
    b.M11 = a.m11 / a.dur;
    b.M12 = a.m12 / a.dur;
    b.M22 = a.m22 / a.dur;
    if (std::isfinite(b.T1)) {
      b.balance = krouskop_talbot_balance(m1, m2, b.T1, b.T2, b.M11, b.M12, b.M22, r, convention);
    } else {
      // No light grain: only the heavy-heavy change is defined.
      b.balance = {nan, nan, nan, nan, nan, nan};
      b.balance.dE22 = krouskop_talbot_dE(m2, m2, b.T2, b.T2, r, convention);
      if (b.M22 > 0.0) b.balance.dK2 = b.balance.dE22;
    }
    out.push_back(b);
  }
  return out;
}

}  // namespace gran
