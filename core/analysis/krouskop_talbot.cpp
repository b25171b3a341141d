#include "core/analysis/krouskop_talbot.h"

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

std::optional<KTBalance> per_collision_balance(const KTBin& bin, double m1, double m2, double r) {
  if (bin.light <= 0 || !std::isfinite(bin.T1) || !std::isfinite(bin.T2)) return std::nullopt;
  return krouskop_talbot_balance(m1, m2, bin.T1, bin.T2, bin.M11, bin.M12, bin.M22, r,
                                 KTConvention::kPerCollision);
}

WindowSplit split_window(const std::vector<OccupationSample>& window, const CollisionTally& before,
                         const CollisionTally& after, double duration) {
  const auto two_by_two = [](const CollisionTally& c) {
    return c.size() == 2 && c[0].size() == 2 && c[1].size() == 2 && c[0][0].size() == 2 &&
           c[0][1].size() == 2 && c[1][0].size() == 2 && c[1][1].size() == 2;
  };
  if (!two_by_two(before) || !two_by_two(after))
    throw std::invalid_argument("split_window: collision tallies must be 2 compartments x 2 x 2");
  WindowSplit w;
  if (window.empty()) return w;
  double heavy[2] = {0, 0}, light[2] = {0, 0}, T1[2] = {0, 0}, T2[2] = {0, 0};
  int nT1[2] = {0, 0}, nT2[2] = {0, 0};
  for (const OccupationSample& s : window) {
    if (s.counts.size() != 2 || s.kinetic.size() != 2 || s.counts[0].size() != 2 ||
        s.counts[1].size() != 2 || s.kinetic[0].size() != 2 || s.kinetic[1].size() != 2)
      throw std::invalid_argument("split_window: samples must have 2 compartments x 2 species");
    for (int c = 0; c < 2; ++c) {
      light[c] += s.counts[c][0];
      heavy[c] += s.counts[c][1];
      if (s.counts[c][0] > 0) T1[c] += s.kinetic[c][0] / s.counts[c][0], ++nT1[c];
      if (s.counts[c][1] > 0) T2[c] += s.kinetic[c][1] / s.counts[c][1], ++nT2[c];
    }
  }
  if (heavy[0] == heavy[1]) return w;
  const int full = heavy[0] > heavy[1] ? 0 : 1;
  w.full = full;
  FullCompartmentSample& k = w.sample;
  k.light = static_cast<int>(std::lround(light[full] / static_cast<double>(window.size())));
  k.T1 = nT1[full] ? T1[full] / nT1[full] : 0.0;
  k.T2 = nT2[full] ? T2[full] / nT2[full] : 0.0;
  const auto& cc = after[full];
  const auto& cp = before[full];
  k.M11 = static_cast<double>(cc[0][0] - cp[0][0]);
  k.M12 = static_cast<double>(cc[0][1] - cp[0][1]);
  k.M22 = static_cast<double>(cc[1][1] - cp[1][1]);
  k.duration = duration;
  if (k.light == 0) k.T1 = 0.0;
  return w;
}

}  // namespace gran
