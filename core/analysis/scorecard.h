// The scorecard against Section V: twelve measured pass/fail rules, one per
// claim of the paper's event-driven figures, each judged on several seeds.
// The drive study (gransim reproduce --figure drive-study) scores every
// candidate drive with it; docs/reproduction.md states the same rules.
//
// PANEL FEATURES (one run, one seed). The heavy species' left fraction f(t),
// sampled once per cycle, after dropping the first `discard` fraction of the
// samples (the transient; 1/4 by default):
//   mean      the mean of f;
//   decided   the fraction of samples with at least 80 % of the heavy grains
//             on one side (f >= 0.8 or f <= 0.2; core/analysis/residence.h's rule);
//   switches  the switches of the hardened signal (80 %, with hysteresis);
//   light first: at each heavy switch, whether the light fraction crossed
//             1/2 in the same direction before the heavy one did (the nearest
//             such crossing; LightFirst);
//   regime    core/analysis/regime.h's label of f on the analysed stretch.
// Per-seed rules (ScoreRules holds the numbers):
//   equidistributed  decided <= 0.1 and |mean - 1/2| <= 0.1
//   switching        switches >= 2 (back and forth) and decided >= 0.25 (a
//                    symmetric gas of 30 heavy grains also reaches 80 % on
//                    one side now and then, ~1e-3 of the time, and so
//                    "switches"; a switching population spends a good part
//                    of its time clustered)
//   localized        switches = 0 and decided >= 0.9
//   broken           decided >= 0.5
//   clustered        decided >= 0.8
//   no clean oscillation   regime != oscillating
// A panel's claim holds when its rule holds on at least 3/4 of its seeds
// (rounded up), so one stochastic outlier among 4 seeds does not decide.
//
// ITEMS (the paper's claims):
//   1  panels4 A and B: equidistributed.
//   2  panels4 C: switching ("the populations appear to move back and
//      forth"), and light first, heavy following where the paper tells that
//      story, panels4-freq-C: the light grains cross first at no fewer than
//      2/3 of its heavy switches pooled over seeds (at least 3). panels4-C's
//      own light-first count is reported beside it, not judged.
//   3  panels4 D: localized.
//   4  panels4-freq A-D: broken; C also switching.
//   5  panels4dp A-D: no clean oscillation.
//   6  snapshot: clustered.
//   7  distribu: plateaus of thousands of cycles (at least 8 complete
//      residence times pooled over seeds, median >= 1000 cycles) and a
//      double-peaked centre-of-mass histogram (core/analysis/distribu_analysis.h).
//   8  distribu: pooled ML mean residence time within a factor 2 of 6e3
//      cycles, and exponential (chi-square p >= 0.01 on >= 15 times); the
//      text says whether the 95 % interval of the mean holds 6e3.
//   9  figpdv: the four v_x^rms (full/empty, light/heavy) within 25 %. Not
//      scored: the calibration fits the drive's scale to these four numbers
//      (server/cli/reproduce/fidelity_study.h), so they are reported with
//      their residuals (ScoreItem::scored = false).
//   10 figpdv: the three fit triples (full both species, empty light, empty
//      heavy): each of A, beta, lambda within 25 %.
//   11 figprofili: heavy hotter near the base, light hotter high up, light
//      density peak above the heavy one, reference lower high up.
//   12 figdeltaE: dK1 > 0 in every N~ bin, growing as N~ falls: rank
//      correlation of dK1 with N~ <= -0.5 over >= 4 bins, eq. f21 with the
//      reduced mass, like collisions counted per participant
//      (core/analysis/distribu_analysis.h, EnergyClaims); the literal
//      reading and the per-collision count are reported beside it.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "core/analysis/distribu_analysis.h"
#include "core/analysis/occupation_series.h"
#include "core/analysis/regime.h"
#include "core/analysis/paper_numbers.h"

namespace gran {

/// "Light first, heavy following" over the heavy switches of a series.
struct LightFirst {
  int switches = 0;     ///< heavy switches with a light crossing to compare
  int light_first = 0;  ///< of which the light fraction crossed 1/2 first
  double median_lead = 0.0;  ///< cycles by which light led (negative: heavy first); NaN if none
};

/// At each switch of the hardened heavy signal (80 %), the heavy left
/// fraction's last crossing of 1/2 before it is compared with the light
/// fraction's crossing of 1/2 in the same direction nearest in time. Needs two
/// compartments, two species and cycles; otherwise returns no switches.
LightFirst light_first(const OccupationSeries& series);

struct PanelFeatures {
  std::size_t samples = 0;  ///< analysed (after the discard)
  double mean = 0.0;        ///< heavy left fraction
  double decided = 0.0;
  int switches = 0;
  LightFirst lead;
  bool regime_ok = false;
  RegimeLabel regime = RegimeLabel::kSymmetric;
};

/// The features of a two-compartment, two-species series (clock: cycles)
/// after dropping the first `discard` fraction. Throws std::invalid_argument
/// on another shape or fewer than 32 analysed samples.
PanelFeatures panel_features(const OccupationSeries& series, double discard = 0.25);

/// The numbers of the rules (see the file comment).
struct ScoreRules {
  double equidistributed_decided_max = 0.1;
  double equidistributed_mean_max = 0.1;  ///< |mean - 1/2|
  int switching_min = 2;
  double switching_decided_min = 0.25;
  double localized_decided_min = 0.9;
  double broken_decided_min = 0.5;
  double clustered_decided_min = 0.8;
  double seed_quorum = 0.75;
  double light_first_share_min = 2.0 / 3.0;
  int light_first_switches_min = 3;
  int plateau_times_min = 8;
  double plateau_median_min = 1000.0;  ///< cycles
  double residence_paper = kPaperMeanResidenceCycles;  ///< cycles
  double residence_factor = 2.0;
  int exponential_times_min = 15;
  double exponential_p_min = 0.01;
  double rms_tolerance = 0.25;
  double fit_tolerance = 0.25;
};

bool equidistributed(const PanelFeatures& f, const ScoreRules& rules = {});
bool switching(const PanelFeatures& f, const ScoreRules& rules = {});
bool localized(const PanelFeatures& f, const ScoreRules& rules = {});
bool broken(const PanelFeatures& f, const ScoreRules& rules = {});
bool clustered(const PanelFeatures& f, const ScoreRules& rules = {});
bool no_clean_oscillation(const PanelFeatures& f, const ScoreRules& rules = {});

/// One panel's claim and the per-seed rule that tests it.
struct PanelClaim {
  const char* preset;
  int item;           ///< the scorecard item it belongs to
  const char* claim;  ///< the paper's words, short
  const char* rule;   ///< the rule's name
  bool (*holds)(const PanelFeatures&, const ScoreRules&);
};
/// The panels the scorecard judges, in item order: one row per claim (a panel
/// with two claims, panels4-freq-C, has two rows). Items 1-6 are made of them.
const std::vector<PanelClaim>& panel_claims();

struct PanelVerdict {
  bool holds = false;
  int seeds_holding = 0, seeds = 0;
  /// "switching on 4/4 seeds: 5-8 switches, 64-72 % of the time with >= 80 %
  /// of the heavy grains on one side, mean heavy left fraction 0.4-0.6".
  std::string measured;
};
/// The claim on one panel's seeds, with the seed quorum of `rules`.
PanelVerdict judge_panel(const PanelClaim& claim, const std::vector<PanelFeatures>& seeds,
                         const ScoreRules& rules = {});

/// The heavy switches and light-first counts of several seeds, summed
/// (median_lead NaN).
LightFirst pooled_light_first(const std::vector<PanelFeatures>& seeds);
/// Light first at no fewer than 2/3 of at least 3 switches (ScoreRules).
bool light_first_holds(const LightFirst& pooled, const ScoreRules& rules = {});

/// What the scorecard judges: every panel's seeds, and the distribu measures
/// pooled over its seeds.
struct ScorecardInput {
  std::map<std::string, std::vector<PanelFeatures>> panels;  ///< preset name -> one per seed
  bool has_distribu = false;
  int distribu_seeds = 0;
  ResidenceStats residence;
  CentreOfMassShape centre_of_mass;
  VelocityMeasures velocities;
  ProfileEstimate full_profiles;       ///< the full compartment, pooled (blocks, dropped bins)
  ProfileEstimate reference_profiles;  ///< the single-compartment reference, pooled
  ProfileClaims profiles;
  EnergyClaims energy;
};

/// One distribu run's raw measures, pooled by pool_distribu.
struct DistribuRunParts {
  const FullEmptyRecord* record = nullptr;
  const std::vector<ResidenceInterval>* intervals = nullptr;
  const Histogram* centre_of_mass = nullptr;
};

/// Fills in's distribu measures from runs of several seeds: the full/empty
/// records merged, the residence times pooled (core/analysis/distribu_analysis.h), the
/// centre-of-mass histograms summed, the references' profile records merged.
/// Nothing is set when `runs` is empty.
void pool_distribu(ScorecardInput& in, const std::vector<DistribuRunParts>& runs,
                   const std::vector<const ProfileRecord*>& references, double barrier_height,
                   double m1, double m2, double r);

struct ScoreItem {
  int number = 0;
  std::string claim;     ///< the paper's claim, short
  bool pass = false;
  std::string measured;  ///< what was measured, with its numbers
  /// false for a calibration target (item 9): reported, not counted.
  bool scored = true;
};

/// The twelve items, in order. A panel or measure that was not run fails its
/// item with "not run".
std::vector<ScoreItem> score(const ScorecardInput& input, const ScoreRules& rules = {});

/// Number of scored items passed.
int score_total(const std::vector<ScoreItem>& items);
/// Number of scored items.
int scored_items(const std::vector<ScoreItem>& items);

}  // namespace gran
