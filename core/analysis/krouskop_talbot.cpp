#include "core/analysis/krouskop_talbot.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "core/util/format.h"

namespace gran {

const char* to_string(KTMu mu) {
  switch (mu) {
    case KTMu::kReducedMass: return "reduced_mass";
    case KTMu::kMassFraction: return "mass_fraction";
  }
  return "?";
}

const char* to_string(KTCount count) {
  switch (count) {
    case KTCount::kPerParticipant: return "per_participant";
    case KTCount::kPerCollision: return "per_collision";
  }
  return "?";
}

std::string to_string(KTReading reading) {
  return std::string(to_string(reading.mu)) + "/" + to_string(reading.count);
}

double krouskop_talbot_dE(double m_m, double m_n, double T_m, double T_n, double r, KTMu mu) {
  if (!(m_m > 0.0) || !(m_n > 0.0))
    throw std::invalid_argument("Krouskop-Talbot: masses " + shortest(m_m) + ", " + shortest(m_n) +
                                ": must be > 0");
  if (!(T_m >= 0.0) || !(T_n >= 0.0))
    throw std::invalid_argument("Krouskop-Talbot: temperatures " + shortest(T_m) + ", " +
                                shortest(T_n) + ": must be >= 0");
  if (!(r >= 0.0 && r <= 1.0))
    throw std::invalid_argument("Krouskop-Talbot: r = " + shortest(r) + ": must be in [0, 1]");
  const double bracket =
      (1.0 + r) * (T_n * m_m + T_m * m_n) / (m_m * (m_m + m_n)) - 2.0 * T_m / m_m;
  const double prefactor =
      mu == KTMu::kReducedMass ? m_m * m_n / (m_m + m_n) : m_m / (m_m + m_n);
  return prefactor * (1.0 + r) / (2.0 * std::sqrt(2.0)) * bracket;
}

KTBalance krouskop_talbot_balance(double m1, double m2, double T1, double T2, double M11,
                                  double M12, double M22, double r, KTReading reading) {
  if (!(M11 >= 0.0 && M12 >= 0.0 && M22 >= 0.0))
    throw std::invalid_argument("Krouskop-Talbot: collision frequencies must be >= 0");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  KTBalance b;
  b.dE11 = krouskop_talbot_dE(m1, m1, T1, T1, r, reading.mu);
  b.dE12 = krouskop_talbot_dE(m1, m2, T1, T2, r, reading.mu);
  b.dE21 = krouskop_talbot_dE(m2, m1, T2, T1, r, reading.mu);
  b.dE22 = krouskop_talbot_dE(m2, m2, T2, T2, r, reading.mu);
  // A like pair's collision is one for each of its two grains.
  const double like = reading.count == KTCount::kPerParticipant ? 2.0 : 1.0;
  const double w11 = like * M11, w22 = like * M22;
  b.dK1 = w11 + M12 > 0.0 ? (b.dE11 * w11 + b.dE12 * M12) / (w11 + M12) : nan;
  b.dK2 = w22 + M12 > 0.0 ? (b.dE21 * M12 + b.dE22 * w22) / (w22 + M12) : nan;
  return b;
}

std::vector<KTBin> bin_by_light_count(const std::vector<FullCompartmentSample>& samples, double m1,
                                      double m2, double r) {
  struct Acc {
    int n = 0;
    double dur = 0.0, t1 = 0.0, t1dur = 0.0, t2 = 0.0, m11 = 0.0, m12 = 0.0, m22 = 0.0;
  };
  std::map<int, Acc> acc;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const FullCompartmentSample& s = samples[i];
    const std::string where = "full-compartment window " + std::to_string(i) + ": ";
    if (s.light < 0)
      throw std::invalid_argument(where + "light = " + std::to_string(s.light) + ", must be >= 0");
    if (!(s.duration > 0.0))
      throw std::invalid_argument(where + "duration = " + shortest(s.duration) + ", must be > 0");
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
    for (KTMu mu : {KTMu::kReducedMass, KTMu::kMassFraction}) {
      for (KTCount count : {KTCount::kPerParticipant, KTCount::kPerCollision}) {
        KTBalance& k = b.readings[static_cast<int>(mu)][static_cast<int>(count)];
        if (std::isfinite(b.T1)) {
          k = krouskop_talbot_balance(m1, m2, b.T1, b.T2, b.M11, b.M12, b.M22, r, {mu, count});
        } else {
          // No light grain: only the heavy-heavy change is defined.
          k = {nan, nan, nan, nan, nan, nan};
          k.dE22 = krouskop_talbot_dE(m2, m2, b.T2, b.T2, r, mu);
          if (b.M22 > 0.0) k.dK2 = k.dE22;
        }
      }
    }
    out.push_back(b);
  }
  return out;
}

WindowSplit split_window(const WindowTally& w) {
  const auto two_by_two = [](const auto& v) {
    return v.size() == 2 && v[0].size() == 2 && v[1].size() == 2;
  };
  if (!two_by_two(w.occupancy) || !two_by_two(w.kinetic) || !two_by_two(w.collisions) ||
      w.collisions[0][0].size() != 2 || w.collisions[1][0].size() != 2) {
    throw std::invalid_argument("split_window: needs 2 compartments of 2 species");
  }
  // Time integrals of the count and of m v^2/2 per compartment and species.
  double n[2][2] = {}, ke[2][2] = {};
  for (int c = 0; c < 2; ++c) {
    for (int mu = 0; mu < 2; ++mu) {
      for (double x : w.occupancy[c][mu]) n[c][mu] += x;
      for (double x : w.kinetic[c][mu]) ke[c][mu] += x;
    }
  }
  WindowSplit s;
  if (!(w.looks > 0.0) || n[0][1] == n[1][1]) return s;
  const int full = n[0][1] > n[1][1] ? 0 : 1;
  s.full = full;
  FullCompartmentSample& k = s.sample;
  k.light = static_cast<int>(std::lround(n[full][0] / w.looks));
  k.T1 = k.light > 0 && n[full][0] > 0.0 ? ke[full][0] / n[full][0] : 0.0;
  k.T2 = n[full][1] > 0.0 ? ke[full][1] / n[full][1] : 0.0;
  const auto& cc = w.collisions[full];
  k.M11 = static_cast<double>(cc[0][0]);
  k.M12 = static_cast<double>(cc[0][1]);
  k.M22 = static_cast<double>(cc[1][1]);
  k.duration = w.t1 - w.t0;
  return s;
}

}  // namespace gran
