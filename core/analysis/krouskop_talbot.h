// The energy balance of figdeltaE: the Krouskop-Talbot average energy change
// per binary collision in a 2D Maxwellian mixture, weighted by the measured
// collision frequencies (Section V, eq. f21).
//
// As printed (eq. f21), with mu_mn = m_m/(m_m + m_n) as the paper defines it
// for the collision rule:
//   dE_mn = mu_mn (1 + r)/(2 sqrt 2) [ (1 + r)(T_n m_m + T_m m_n)/(m_m (m_m + m_n)) - 2 T_m/m_m ].
// Units: mu_mn is a pure number and T/m a squared velocity, so the printed
// dE_mn is a squared velocity (cm^2/s^2 with T in erg and m in g), not an
// energy; that is what KTConvention::kPrinted computes, literally.
//
// Derivation (KTConvention::kPerCollision). A particle of mass m_m hit by one
// of mass m_n along the unit vector n gets v_m' = v_m - mu_nm (1 + r) g_n n,
// g_n = n.(v_m - v_n) > 0, so its kinetic energy changes by
//   dE = m_m mu_nm (1 + r) g_n [ mu_nm (1 + r) g_n / 2 - n.v_m ].
// For Maxwellians, each velocity component has variance T/m, g_n is Gaussian
// with variance s^2 = T_m/m_m + T_n/m_n and E[n.v_m | g_n] = (T_m/m_m) g_n/s^2.
// Collisions happen at a rate proportional to g_n (flux), so per collision
// <g_n^2> = int g^3 e^(-g^2/2s^2) / int g e^(-g^2/2s^2) = 2 s^2 and
// <g_n n.v_m> = 2 T_m/m_m, giving, in erg per collision,
//   dE_mn = m_m mu_nm (1 + r) [ (1 + r)(T_n m_m + T_m m_n)/(m_m (m_m + m_n)) - 2 T_m/m_m ]
// (m_m mu_nm = m_m m_n/(m_m + m_n) is the reduced mass). The bracket is the
// printed one; the prefactor differs from the printed one by the factor
// 2 sqrt(2) m_n. Both vanish with the bracket, so the sign of each dE_mn is
// the same, but the weighted averages dK1, dK2 below mix dE_m1 and dE_m2 with
// different factors m_n and can differ in sign between the conventions.
//
// Weighted averages, M_mn collisions per unit time between species m and n:
//   dK1 = (dE11 M11 + dE12 M12)/(M11 + M12),  dK2 = (dE21 M12 + dE22 M22)/(M22 + M12).
// Species index 1 is the light species, 2 the heavy one; temperatures are
// T = <m v^2/2> per particle (in 2D, the Maxwellian temperature).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/edmd/sample.h"

namespace gran {

enum class KTConvention { kPrinted, kPerCollision };
const char* to_string(KTConvention convention);

/// dE_mn for a particle of mass m_m at temperature T_m colliding with one of
/// mass m_n at T_n, restitution r. Throws std::invalid_argument unless the
/// masses are > 0, the temperatures >= 0 and r in [0, 1].
double krouskop_talbot_dE(double m_m, double m_n, double T_m, double T_n, double r,
                          KTConvention convention = KTConvention::kPrinted);

struct KTBalance {
  double dE11 = 0.0, dE12 = 0.0, dE21 = 0.0, dE22 = 0.0;
  double dK1 = 0.0;  ///< NaN when M11 + M12 = 0
  double dK2 = 0.0;  ///< NaN when M22 + M12 = 0
};

/// The four dE_mn and dK1, dK2 from the partial temperatures and the
/// collision frequencies (any common unit; only their ratios enter).
KTBalance krouskop_talbot_balance(double m1, double m2, double T1, double T2, double M11,
                                  double M12, double M22, double r,
                                  KTConvention convention = KTConvention::kPrinted);

/// One sample of the full compartment (the one holding most heavy grains).
struct FullCompartmentSample {
  int light = 0;          ///< N~: light grains in the full compartment
  double T1 = 0.0;        ///< light partial temperature there (ignored when light = 0)
  double T2 = 0.0;        ///< heavy partial temperature there
  double M11 = 0.0;       ///< light-light collisions there during the sample interval
  double M12 = 0.0;       ///< light-heavy collisions
  double M22 = 0.0;       ///< heavy-heavy collisions
  double duration = 0.0;  ///< the sample interval, > 0
};

/// One bin of N~: duration-weighted mean temperatures, collision rates
/// (total counts / total duration) and the balance at those values.
struct KTBin {
  int light = 0;
  int samples = 0;
  double duration = 0.0;
  double T1 = 0.0, T2 = 0.0;  ///< NaN where undefined (T1 when N~ = 0)
  double M11 = 0.0, M12 = 0.0, M22 = 0.0;
  KTBalance balance;  ///< at N~ = 0 only dE22 (and dK2 = dE22 when M22 > 0), the rest NaN
};

/// Bins the samples by N~ (one bin per value present, ascending). Throws
/// std::invalid_argument naming the first bad sample.
std::vector<KTBin> bin_by_light_count(const std::vector<FullCompartmentSample>& samples, double m1,
                                      double m2, double r,
                                      KTConvention convention = KTConvention::kPrinted);

/// The balance of a bin in the per-collision convention (erg), at the bin's
/// mean temperatures and collision rates; nullopt where the bin has no light
/// temperature (N~ = 0) or a temperature is not finite.
std::optional<KTBalance> per_collision_balance(const KTBin& bin, double m1, double m2, double r);

/// Cumulative disk-disk collision counts [compartment][species a][species b]
/// (a <= b used), as Observables::collisions holds them.
using CollisionTally = std::vector<std::vector<std::vector<std::uint64_t>>>;

/// One window of a run with two compartments and two species (0 light,
/// 1 heavy) split into its full and empty compartments.
struct WindowSplit {
  /// The compartment holding more heavy grains summed over the window's
  /// samples; -1 when they are split evenly or the window has no sample.
  int full = -1;
  /// The full compartment over the window (valid when full >= 0): N~ the
  /// mean light count rounded, T1, T2 the means over the samples of
  /// kinetic / count there (samples with none of the species left out; T1 = 0
  /// when N~ = 0), M_mn the increments of the cumulative counts there between
  /// `before` (the window's start) and `after` (its end), duration as given.
  FullCompartmentSample sample;
};

/// Used by `gransim reproduce --figure distribu` and the sessions' energy
/// windows (GET /api/sessions/{id}/analysis/energy). Throws
/// std::invalid_argument unless the samples and both tallies have two
/// compartments of two species.
WindowSplit split_window(const std::vector<OccupationSample>& window, const CollisionTally& before,
                         const CollisionTally& after, double duration);

}  // namespace gran
