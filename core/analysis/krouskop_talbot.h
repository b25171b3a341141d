// The energy balance of figdeltaE: the Krouskop-Talbot average energy change
// per binary collision in a 2D Maxwellian mixture, weighted by the measured
// collision frequencies (Section V, eq. f21).
//
// Eq. f21:
//   dE_mn = mu_mn (1 + r)/(2 sqrt 2) [ (1 + r)(T_n m_m + T_m m_n)/(m_m (m_m + m_n)) - 2 T_m/m_m ].
// The bracket has units of T/m, a squared velocity, so for dE_mn to be an
// energy mu_mn must be a mass: the reduced mass m_m m_n/(m_m + m_n)
// (KTMu::kReducedMass, the default). The paper reuses the symbol of its
// collision rule, where mu_mn = m_m/(m_m + m_n) is a mass fraction; read
// literally (KTMu::kMassFraction) dE_mn is a squared velocity (cm^2/s^2), and
// the weight of dE_12 against dE_11 in dK1 moves by m_2/m_1.
// Check of the reduced reading: for equal masses at equal T,
//   dE = -(1 - r^2) T / (4 sqrt 2).
// And the collision rule itself: a grain of mass m_m hit by one of mass m_n
// along n gets v_m' = v_m - mu_nm (1 + r) g_n n, g_n = n.(v_m - v_n) > 0.
// Averaged over Maxwellians with the flux weight g_n (per collision:
// <g_n^2> = 2 (T_m/m_m + T_n/m_n), <g_n n.v_m> = 2 T_m/m_m) its energy change
// is m_m m_n/(m_m + m_n) (1 + r) [the same bracket] = 2 sqrt 2 dE_mn of the
// reduced reading: the same sign for every pair and the same relative
// weights, so dK1 and dK2 have the sign of the collision rule's average
// (tests/analysis/krouskop_talbot_test.cpp checks it by Monte Carlo).
//
// Weighted averages, M_mn collisions per unit time between species m and n:
//   printed  dK1 = (dE11 M11 + dE12 M12)/(M11 + M12),
//            dK2 = (dE21 M12 + dE22 M22)/(M22 + M12)   (KTCount::kPerCollision);
//   per participant: a light-light collision is a collision for both light
//   grains, so a light grain meets light grains 2 M11 times per unit time
//   (summed over the light grains) and heavy ones M12 times; the average
//   energy change of a light grain per collision it takes part in is
//            dK1 = (2 dE11 M11 + dE12 M12)/(2 M11 + M12),
//            dK2 = (dE21 M12 + 2 dE22 M22)/(2 M22 + M12)   (KTCount::kPerParticipant,
//   the default: the paper's "average energy changes per particle and per
//   collision").
// Species index 1 is the light species, 2 the heavy one; temperatures are
// T = <m v^2/2> per particle (in 2D, the Maxwellian temperature).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/edmd/observables.h"

namespace gran {

/// Eq. f21's mu_{mu nu}.
enum class KTMu {
  kReducedMass,   ///< m_m m_n/(m_m + m_n): dE in erg (the default)
  kMassFraction,  ///< m_m/(m_m + m_n), the collision rule's symbol read literally: dE in cm^2/s^2
};
/// How M_11 and M_22 enter dK1 and dK2.
enum class KTCount {
  kPerParticipant,  ///< twice: once for each grain of the like pair (the default)
  kPerCollision,    ///< once, as printed
};
const char* to_string(KTMu mu);
const char* to_string(KTCount count);

/// One reading of eq. f21 and of the weights of dK.
struct KTReading {
  KTMu mu = KTMu::kReducedMass;
  KTCount count = KTCount::kPerParticipant;
};
/// "reduced_mass/per_participant" and so on.
std::string to_string(KTReading reading);
/// The four readings, the default first, then the literal one.
inline constexpr KTReading kKTReadings[4] = {{KTMu::kReducedMass, KTCount::kPerParticipant},
                                             {KTMu::kMassFraction, KTCount::kPerCollision},
                                             {KTMu::kReducedMass, KTCount::kPerCollision},
                                             {KTMu::kMassFraction, KTCount::kPerParticipant}};

/// dE_mn for a particle of mass m_m at temperature T_m colliding with one of
/// mass m_n at T_n, restitution r. Throws std::invalid_argument unless the
/// masses are > 0, the temperatures >= 0 and r in [0, 1].
double krouskop_talbot_dE(double m_m, double m_n, double T_m, double T_n, double r,
                          KTMu mu = KTMu::kReducedMass);

struct KTBalance {
  double dE11 = 0.0, dE12 = 0.0, dE21 = 0.0, dE22 = 0.0;
  double dK1 = 0.0;  ///< NaN when no light grain collides (M11 + M12 = 0)
  double dK2 = 0.0;  ///< NaN when no heavy grain collides (M22 + M12 = 0)
};

/// The four dE_mn and dK1, dK2 from the partial temperatures and the
/// collision frequencies (any common unit; only their ratios enter).
KTBalance krouskop_talbot_balance(double m1, double m2, double T1, double T2, double M11,
                                  double M12, double M22, double r, KTReading reading = {});

/// One window of the full compartment (the one holding most heavy grains).
struct FullCompartmentSample {
  int light = 0;          ///< N~: light grains in the full compartment (time average, rounded)
  double T1 = 0.0;        ///< light partial temperature there (ignored when light = 0)
  double T2 = 0.0;        ///< heavy partial temperature there
  double M11 = 0.0;       ///< light-light collisions there during the window
  double M12 = 0.0;       ///< light-heavy collisions
  double M22 = 0.0;       ///< heavy-heavy collisions
  double duration = 0.0;  ///< the window, s, > 0
};

/// One bin of N~: duration-weighted mean temperatures, collision rates
/// (total counts / total duration) and the balance at those values in every
/// reading.
struct KTBin {
  int light = 0;
  int samples = 0;  ///< windows
  double duration = 0.0;
  double T1 = 0.0, T2 = 0.0;  ///< NaN where undefined (T1 when N~ = 0)
  double M11 = 0.0, M12 = 0.0, M22 = 0.0;
  /// [mu][count], in the order of KTMu and KTCount. At N~ = 0 only dE22
  /// (and dK2 = dE22 when M22 > 0), the rest NaN.
  KTBalance readings[2][2];
  const KTBalance& balance(KTReading r = {}) const {
    return readings[static_cast<int>(r.mu)][static_cast<int>(r.count)];
  }
};

/// Bins the windows by N~ (one bin per value present, ascending). Throws
/// std::invalid_argument naming the first bad window.
std::vector<KTBin> bin_by_light_count(const std::vector<FullCompartmentSample>& samples, double m1,
                                      double m2, double r);

/// One window of a run with two compartments and two species (0 light,
/// 1 heavy) split into its full and empty compartments.
struct WindowSplit {
  /// The compartment holding more heavy grains over the window (the larger
  /// time integral of its heavy count); -1 when they are equal or the window
  /// saw no look.
  int full = -1;
  /// The full compartment over the window (valid when full >= 0): N~ its
  /// time-averaged light count rounded; T1, T2 the exact time averages of
  /// <m v^2/2> per grain there (the engine's integrals along every flight,
  /// every phase of the drive; T1 = 0 when N~ = 0), M_mn its collisions in
  /// the window, the duration the window's.
  FullCompartmentSample sample;
};

/// Used by `gransim reproduce --figure distribu` and the sessions' energy
/// windows (GET /api/sessions/{id}/analysis/energy). Throws
/// std::invalid_argument unless the window has two compartments of two
/// species.
WindowSplit split_window(const WindowTally& window);

}  // namespace gran
