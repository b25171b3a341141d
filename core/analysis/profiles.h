// The paper's claims about the vertical profiles of figprofili, as numbers
// from the time-averaged profiles of the full compartment and of the
// single-compartment reference run (core/edmd/observables.h, Profiles).
//
// Species 0 is light, 1 heavy. Above a height h means the bins with centre
// z > h. Sums over bins are sums of the bin values (all bins have the same
// width, which cancels in every ratio below). A bin whose density or
// temperature is not finite (a bin core/analysis/profile_record.h dropped as
// too sparse) is left out of everything below, and of both sides of a
// full/reference ratio.
//   heavy_hotter_at_base     T_1 > T_0 in the lowest bin where both are present;
//   temperature_crossover_z  the centre of the first bin, from below, at which
//                            T_0 > T_1 after a bin with T_1 > T_0 (NaN if none);
//   density_peak_z[mu]       the centre of the bin of largest n_mu;
//   light_fraction_above     sum_{z>h} n_0 / sum_{z>h} (n_0 + n_1);
//   log_slope[mu]            the slope of the least-squares line of ln T_mu(z)
//                            over the bins above h where n_mu > 0 and T_mu > 0,
//                            1/cm (NaN with fewer than 3 such bins): < 0 is the
//                            paper's "exponential decay", at the rate -log_slope;
//   log_slope_error[mu]      its standard error from the residuals (NaN with
//                            fewer than 4 bins);
//   decay_length[mu]         -1/log_slope, cm (negative: T rises with height);
//   density_ratio_above[mu]  sum_{z>h} n_mu(full) / sum_{z>h} n_mu(reference);
//   temperature_ratio_above[mu]  the same for the density-weighted mean T_mu above h;
//   temperature_base[mu], temperature_above[mu]  density-weighted mean T_mu
//                            over the bins with z < h/2 (near the base) and z > h.
// The statements of the scorecard (core/analysis/scorecard.h, item 11) are the
// predicates below: heavy hotter near the base and light hotter high up by
// the band means (not by one bin, which a few grains decide), the light
// density peak above the heavy one, and the reference lower in both n and T
// above h for both species.
// The reference must have the same bins as the full profiles (else throws).
#pragma once

#include <vector>

#include "core/edmd/observables.h"

namespace gran {

struct ProfileClaims {
  bool heavy_hotter_at_base = false;
  double temperature_crossover_z = 0.0;
  std::vector<double> density_peak_z;  ///< per species
  double light_fraction_above = 0.0;
  std::vector<double> log_slope;                ///< per species, 1/cm
  std::vector<double> log_slope_error;          ///< per species, 1/cm
  std::vector<double> decay_length;             ///< per species, cm
  std::vector<double> density_ratio_above;      ///< per species; empty without reference
  std::vector<double> temperature_ratio_above;  ///< per species; empty without reference
  std::vector<double> temperature_base;         ///< per species, erg (NaN where empty)
  std::vector<double> temperature_above;        ///< per species, erg (NaN where empty)

  bool heavy_hotter_near_base() const { return temperature_base[1] > temperature_base[0]; }
  bool light_hotter_high_up() const { return temperature_above[0] > temperature_above[1]; }
  bool light_peak_above_heavy() const { return density_peak_z[0] > density_peak_z[1]; }
  bool mostly_light_above() const { return light_fraction_above > 0.5; }
  /// false without a reference.
  bool reference_lower_high_up() const;
};

/// The numbers above for two-species profiles; `reference` may be null.
/// Throws std::invalid_argument on profiles without two species or with
/// inconsistent bins.
ProfileClaims profile_claims(const Profiles& full, const Profiles* reference, double h);

}  // namespace gran
