#include "core/analysis/scorecard.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/analysis/residence.h"
#include "core/util/format.h"
#include "core/util/task.h"

namespace gran {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The samples from index `from` on.
OccupationSeries tail(const OccupationSeries& s, std::size_t from) {
  OccupationSeries out;
  out.compartments = s.compartments;
  out.species = s.species;
  const std::size_t row = static_cast<std::size_t>(s.compartments * s.species);
  out.t.assign(s.t.begin() + from, s.t.end());
  if (!s.cycle.empty()) out.cycle.assign(s.cycle.begin() + from, s.cycle.end());
  out.counts.assign(s.counts.begin() + from * row, s.counts.end());
  return out;
}

int quorum(std::size_t seeds, double share) {
  return static_cast<int>(std::ceil(share * static_cast<double>(seeds) - 1e-9));
}

// How many of a panel's seeds satisfy `rule`, as "k of n".
template <class Rule>
int count_seeds(const std::vector<PanelFeatures>& seeds, Rule rule) {
  int k = 0;
  for (const PanelFeatures& f : seeds) k += rule(f) ? 1 : 0;
  return k;
}

std::string seeds_text(const std::vector<PanelFeatures>& seeds) {
  std::string s;
  for (const PanelFeatures& f : seeds) {
    if (!s.empty()) s += ", ";
    s += significant(f.mean, 2) + "/" + significant(f.decided, 2) + "/" + std::to_string(f.switches);
  }
  return s;
}

bool within(double measured, double paper, double tolerance) {
  return std::isfinite(measured) && std::fabs(measured - paper) <= tolerance * std::fabs(paper);
}

}  // namespace

LightFirst light_first(const OccupationSeries& s) {
  LightFirst out;
  out.median_lead = kNaN;
  if (s.compartments != 2 || s.species != 2 || s.cycle.size() != s.size() || s.size() < 2) {
    return out;
  }
  const std::vector<double> fl = left_fraction(s, 0), fh = left_fraction(s, 1);
  std::vector<double> up, down;  // light crossings of 1/2, cycles
  for (std::size_t j = 1; j < fl.size(); ++j) {
    if (fl[j - 1] < 0.5 && fl[j] >= 0.5) up.push_back(s.cycle[j]);
    if (fl[j - 1] > 0.5 && fl[j] <= 0.5) down.push_back(s.cycle[j]);
  }
  std::vector<double> leads;
  int state = 0;
  long cross_i = -1;
  bool cross_up = false;
  for (std::size_t i = 1; i < fh.size(); ++i) {
    if (fh[i - 1] < 0.5 && fh[i] >= 0.5) cross_i = static_cast<long>(i), cross_up = true;
    if (fh[i - 1] > 0.5 && fh[i] <= 0.5) cross_i = static_cast<long>(i), cross_up = false;
    const int now = fh[i] >= 0.8 ? 1 : fh[i] <= 0.2 ? -1 : 0;
    if (now == 0 || now == state) continue;
    if (state != 0 && cross_i >= 0) {
      const std::vector<double>& a = cross_up ? up : down;
      const double tc = s.cycle[static_cast<std::size_t>(cross_i)];
      const long k = std::lower_bound(a.begin(), a.end(), tc) - a.begin();
      double best = kNaN;
      for (long m : {k - 1, k}) {
        if (m < 0 || m >= static_cast<long>(a.size())) continue;
        if (!std::isfinite(best) || std::fabs(a[m] - tc) < std::fabs(best - tc)) best = a[m];
      }
      if (std::isfinite(best)) {
        leads.push_back(tc - best);
        if (tc - best > 0) ++out.light_first;
      }
    }
    state = now;
  }
  out.switches = static_cast<int>(leads.size());
  if (!leads.empty()) {
    std::sort(leads.begin(), leads.end());
    out.median_lead = leads[leads.size() / 2];
  }
  return out;
}

PanelFeatures panel_features(const OccupationSeries& series, double discard) {
  if (series.compartments != 2 || series.species != 2) {
    throw std::invalid_argument("panel_features: needs two compartments of two species");
  }
  if (!(discard >= 0.0 && discard < 1.0)) {
    throw std::invalid_argument("panel_features: discard must lie in [0, 1)");
  }
  const std::size_t from = static_cast<std::size_t>(discard * static_cast<double>(series.size()));
  const OccupationSeries s = tail(series, from);
  if (s.size() < 32) {
    throw std::invalid_argument("panel_features: " + std::to_string(s.size()) +
                                " samples after the discard; needs at least 32");
  }
  PanelFeatures f;
  f.samples = s.size();
  const std::vector<double> fh = left_fraction(s, 1);
  const std::vector<double> clock = series_clock(s, !s.cycle.empty());
  double sum = 0.0;
  std::size_t decided = 0;
  for (double x : fh) {
    sum += x;
    if (x >= 0.8 || x <= 0.2) ++decided;
  }
  f.mean = sum / static_cast<double>(fh.size());
  f.decided = static_cast<double>(decided) / static_cast<double>(fh.size());
  const HardenedSignal h = harden(clock, fh, 0.8);
  for (std::size_t i = h.first_decided + 1; i < h.state.size(); ++i) {
    if (h.state[i] != h.state[i - 1]) ++f.switches;
  }
  f.lead = light_first(s);
  try {
    SeriesRegimeOptions o;
    o.discard = 0.0;
    f.regime = classify_regime(clock, fh, o).regime;
    f.regime_ok = true;
  } catch (const TaskStopped&) {
    throw;  // a cancelled or late task is not a regime that failed
  } catch (const std::exception&) {
    f.regime_ok = false;
  }
  return f;
}

bool equidistributed(const PanelFeatures& f, const ScoreRules& r) {
  return f.decided <= r.equidistributed_decided_max &&
         std::fabs(f.mean - 0.5) <= r.equidistributed_mean_max;
}
bool switching(const PanelFeatures& f, const ScoreRules& r) {
  return f.switches >= r.switching_min && f.decided >= r.switching_decided_min;
}
bool localized(const PanelFeatures& f, const ScoreRules& r) {
  return f.switches == 0 && f.decided >= r.localized_decided_min;
}
bool broken(const PanelFeatures& f, const ScoreRules& r) { return f.decided >= r.broken_decided_min; }
bool clustered(const PanelFeatures& f, const ScoreRules& r) {
  return f.decided >= r.clustered_decided_min;
}
bool no_clean_oscillation(const PanelFeatures& f, const ScoreRules&) {
  return f.regime_ok && f.regime != RegimeLabel::kOscillating;
}

void pool_distribu(ScorecardInput& in, const std::vector<DistribuRunParts>& runs,
                   const std::vector<const ProfileRecord*>& references, double barrier_height,
                   double m1, double m2, double r) {
  if (runs.empty()) return;
  FullEmptyRecord pooled;
  std::vector<std::vector<ResidenceInterval>> intervals;
  Histogram com;
  for (const DistribuRunParts& p : runs) {
    if (p.record) pooled.merge(*p.record);
    if (p.intervals) intervals.push_back(*p.intervals);
    if (p.centre_of_mass) {
      const Histogram& h = *p.centre_of_mass;
      if (com.counts.empty()) {
        com = h;
      } else if (com.counts.size() == h.counts.size()) {
        for (std::size_t i = 0; i < com.counts.size(); ++i) com.counts[i] += h.counts[i];
      }
    }
  }
  in.has_distribu = true;
  in.distribu_seeds = static_cast<int>(runs.size());
  in.residence = pooled_residence(intervals);
  if (com.counts.size() >= 40) in.centre_of_mass = centre_of_mass_shape(com);
  in.velocities = velocity_measures(pooled);
  ProfileRecord ref;
  for (const ProfileRecord* p : references)
    if (p) ref.merge(*p);
  in.full_profiles = pooled.full.estimate();
  in.reference_profiles = ref.estimate();
  const Profiles& full = in.full_profiles.mean;
  const Profiles& reference = in.reference_profiles.mean;
  if (!full.z.empty()) {
    in.profiles =
        profile_claims(full, reference.z.size() == full.z.size() ? &reference : nullptr,
                       barrier_height);
  }
  in.energy = energy_claims(pooled.windows, m1, m2, r);
}

int score_total(const std::vector<ScoreItem>& items) {
  int n = 0;
  for (const ScoreItem& i : items) n += i.scored && i.pass ? 1 : 0;
  return n;
}

int scored_items(const std::vector<ScoreItem>& items) {
  int n = 0;
  for (const ScoreItem& i : items) n += i.scored ? 1 : 0;
  return n;
}

const std::vector<PanelClaim>& panel_claims() {
  static const std::vector<PanelClaim> table = {
      {"panels4-A", 1, "nearly equidistributed", "equidistributed", equidistributed},
      {"panels4-B", 1, "nearly equidistributed", "equidistributed", equidistributed},
      {"panels4-C", 2, "populations switch back and forth", "switching", switching},
      {"panels4-D", 3, "localized in one compartment after a transient, longer than the run",
       "localized", localized},
      {"panels4-freq-A", 4, "the symmetric state breaks down", "broken", broken},
      {"panels4-freq-B", 4, "the symmetric state breaks down", "broken", broken},
      {"panels4-freq-C", 4, "the symmetric state breaks down", "broken", broken},
      {"panels4-freq-C", 4, "the populations oscillate", "switching", switching},
      {"panels4-freq-D", 4, "the symmetric state breaks down", "broken", broken},
      {"panels4dp-A", 5, "no clean oscillation", "no clean oscillation", no_clean_oscillation},
      {"panels4dp-B", 5, "no clean oscillation", "no clean oscillation", no_clean_oscillation},
      {"panels4dp-C", 5, "no clean oscillation", "no clean oscillation", no_clean_oscillation},
      {"panels4dp-D", 5, "no clean oscillation", "no clean oscillation", no_clean_oscillation},
      {"snapshot", 6, "clustered", "clustered", clustered},
  };
  return table;
}

namespace {
std::string range_text(double lo, double hi, int digits, const char* unit) {
  const std::string a = significant(lo, digits), b = significant(hi, digits);
  return (a == b ? a : a + "-" + b) + unit;
}

// A percentage as a reader writes it: 2 digits below 10 %, whole above.
std::string percent(double p) {
  return p < 9.95 ? significant(p, 2) : std::to_string(static_cast<long>(std::lround(p)));
}
}  // namespace

PanelVerdict judge_panel(const PanelClaim& claim, const std::vector<PanelFeatures>& seeds,
                         const ScoreRules& rules) {
  PanelVerdict v;
  v.seeds = static_cast<int>(seeds.size());
  if (seeds.empty()) {
    v.measured = "not run";
    return v;
  }
  v.seeds_holding = count_seeds(seeds, [&](const PanelFeatures& f) { return claim.holds(f, rules); });
  v.holds = v.seeds_holding >= quorum(seeds.size(), rules.seed_quorum);
  int sw_lo = seeds[0].switches, sw_hi = sw_lo;
  double d_lo = seeds[0].decided, d_hi = d_lo, m_lo = seeds[0].mean, m_hi = m_lo;
  for (const PanelFeatures& f : seeds) {
    sw_lo = std::min(sw_lo, f.switches), sw_hi = std::max(sw_hi, f.switches);
    d_lo = std::min(d_lo, f.decided), d_hi = std::max(d_hi, f.decided);
    m_lo = std::min(m_lo, f.mean), m_hi = std::max(m_hi, f.mean);
  }
  v.measured = std::string(claim.rule) + " on " + std::to_string(v.seeds_holding) + "/" +
               std::to_string(v.seeds) + " seeds: " +
               range_text(sw_lo, sw_hi, 3, sw_hi == 1 ? " switch" : " switches") + ", " +
               (percent(100 * d_lo) == percent(100 * d_hi)
                    ? percent(100 * d_lo)
                    : percent(100 * d_lo) + "-" + percent(100 * d_hi)) +
               " %" +
               " of the time with >= 80 % of the heavy grains on one side, mean heavy left "
               "fraction " +
               range_text(m_lo, m_hi, 2, "");
  return v;
}

LightFirst pooled_light_first(const std::vector<PanelFeatures>& seeds) {
  LightFirst out;
  for (const PanelFeatures& f : seeds) {
    out.switches += f.lead.switches;
    out.light_first += f.lead.light_first;
  }
  out.median_lead = kNaN;
  return out;
}

bool light_first_holds(const LightFirst& pooled, const ScoreRules& rules) {
  return pooled.switches >= rules.light_first_switches_min &&
         pooled.light_first >= rules.light_first_share_min * pooled.switches - 1e-9;
}

std::vector<ScoreItem> score(const ScorecardInput& in, const ScoreRules& rules) {
  std::vector<ScoreItem> items;
  static const std::vector<PanelFeatures> none;
  auto seeds_of = [&](const std::string& name) -> const std::vector<PanelFeatures>& {
    const auto it = in.panels.find(name);
    return it == in.panels.end() ? none : it->second;
  };
  // An item on panels: every claim of the table with its number holds on its
  // seeds' quorum. `text` gets "name rule k/n seeds (mean/decided/switches ...)".
  auto panels_hold = [&](int item, std::string& text) {
    bool all = true;
    for (const PanelClaim& c : panel_claims()) {
      if (c.item != item) continue;
      const std::vector<PanelFeatures>& seeds = seeds_of(c.preset);
      if (!text.empty()) text += "; ";
      if (seeds.empty()) {
        text += std::string(c.preset) + " not run";
        all = false;
        continue;
      }
      const PanelVerdict v = judge_panel(c, seeds, rules);
      all = all && v.holds;
      text += std::string(c.preset) + " " + c.rule + " " + std::to_string(v.seeds_holding) + "/" +
              std::to_string(v.seeds) + " seeds (mean/decided/switches " + seeds_text(seeds) + ")";
    }
    return all;
  };
  auto add = [&](int number, const std::string& claim, bool pass, const std::string& measured) {
    items.push_back({number, claim, pass, measured, true});
  };

  {
    std::string t;
    const bool ok = panels_hold(1, t);
    add(1, "panels4 A, B: nearly equidistributed", ok, t);
  }
  {
    std::string t;
    bool ok = panels_hold(2, t);
    // Light first where the paper tells it (panels4-freq-C); panels4-C's beside it.
    const LightFirst lead = pooled_light_first(seeds_of("panels4-freq-C"));
    const LightFirst lead_c = pooled_light_first(seeds_of("panels4-C"));
    ok = ok && light_first_holds(lead, rules);
    t += "; light first on panels4-freq-C at " + std::to_string(lead.light_first) + " of " +
         std::to_string(lead.switches) + " heavy switches (on panels4-C, not judged: " +
         std::to_string(lead_c.light_first) + " of " + std::to_string(lead_c.switches) + ")";
    add(2, "panels4 C: switches back and forth; light first, heavy following (panels4-freq C)", ok, t);
  }
  {
    std::string t;
    const bool ok = panels_hold(3, t);
    add(3, "panels4 D: localized after a transient", ok, t);
  }
  {
    std::string t;
    const bool ok = panels_hold(4, t);
    add(4, "panels4-freq A-D: symmetric state breaks down; C switches", ok, t);
  }
  {
    std::string t;
    const bool ok = panels_hold(5, t);
    add(5, "panels4dp A-D: no clean oscillation", ok, t);
  }
  {
    std::string t;
    const bool ok = panels_hold(6, t);
    add(6, "snapshot: clustered", ok, t);
  }
  if (!in.has_distribu) {
    for (int k = 7; k <= 12; ++k) add(k, "distribu", false, "not run");
    items[8].scored = false;  // item 9, the calibration target
    return items;
  }
  const std::string seeds = " (" + std::to_string(in.distribu_seeds) + " seeds pooled)";
  {
    const ResidenceStats& r = in.residence;
    const int n = static_cast<int>(r.times.size());
    const bool plateaus = n >= rules.plateau_times_min && r.median >= rules.plateau_median_min;
    const bool two_peaks = in.centre_of_mass.double_peaked;
    add(7, "distribu: plateaus of thousands of cycles, double-peaked centre of mass",
        plateaus && two_peaks,
        std::to_string(n) + " complete residence times, median " + significant(r.median) +
            " cycles; centre of mass " + (two_peaks ? "double-peaked" : "not double-peaked") +
            " (peaks " + significant(in.centre_of_mass.peak_left) + ", " +
            significant(in.centre_of_mass.peak_right) + ", middle " + significant(in.centre_of_mass.middle) + ")" +
            seeds);
  }
  {
    const ResidenceStats& r = in.residence;
    const double lo = rules.residence_paper / rules.residence_factor;
    const double hi = rules.residence_paper * rules.residence_factor;
    const bool mean_ok = std::isfinite(r.fit.mean) && r.fit.mean >= lo && r.fit.mean <= hi;
    const bool expo = static_cast<int>(r.times.size()) >= rules.exponential_times_min &&
                      std::isfinite(r.gof_p) && r.gof_p >= rules.exponential_p_min;
    const bool ci_holds = r.fit.ci_lo <= rules.residence_paper && rules.residence_paper <= r.fit.ci_hi;
    const std::string paper = paper_residence_text(rules.residence_paper);
    add(8, "distribu: mean residence ~" + paper + " T (factor " + significant(rules.residence_factor) +
               "), exponential",
        mean_ok && expo,
        "mean " + significant(r.fit.mean) + " cycles (95 % CI " + significant(r.fit.ci_lo) + " - " +
            significant(r.fit.ci_hi) + (ci_holds ? ", which holds " : ", which excludes ") + paper +
            "; " + std::to_string(r.fit.complete) + " times), cv " +
            significant(r.fit.cv, 2) + ", chi-square p " + significant(r.gof_p, 2) + " on " +
            std::to_string(r.gof_bins) + " bins" + seeds);
  }
  const PaperVelocities paper;
  {
    bool ok = true;
    std::string t;
    const char* side[2] = {"full", "empty"};
    const char* sp[2] = {"light", "heavy"};
    for (int s = 0; s < 2; ++s) {
      for (int mu = 0; mu < 2; ++mu) {
        const double v = in.velocities.side[s][mu].v_rms;
        ok = ok && within(v, paper.rms[s][mu], rules.rms_tolerance);
        if (!t.empty()) t += ", ";
        t += std::string(side[s]) + " " + sp[mu] + " " + significant(v) + " (paper " +
             significant(paper.rms[s][mu], 4) + ")";
      }
    }
    add(9, "figpdv: the four v_x^rms within 25 % (calibration target, not scored)", ok,
        t + " cm/s" + seeds);
    items.back().scored = false;
  }
  {
    bool ok = true;
    std::string t;
    auto triple = [&](const char* name, const VelocityStats& v, const VelocityLaw& p) {
      if (!t.empty()) t += "; ";
      if (!v.fitted) {
        ok = false;
        t += std::string(name) + " not fitted (" + v.fit_error + ")";
        return;
      }
      const VelocityLaw& f = v.fit.law;
      ok = ok && within(f.A, p.A, rules.fit_tolerance) &&
           within(f.beta, p.beta, rules.fit_tolerance) &&
           within(f.lambda, p.lambda, rules.fit_tolerance);
      t += std::string(name) + " A " + significant(f.A) + ", beta " + significant(f.beta) + ", lambda " +
           significant(f.lambda) + " (paper " + significant(p.A) + ", " + significant(p.beta) + ", " + significant(p.lambda) + ")";
    };
    triple("full", in.velocities.full_both, paper.full_both);
    triple("empty light", in.velocities.side[kEmpty][0], paper.empty[0]);
    triple("empty heavy", in.velocities.side[kEmpty][1], paper.empty[1]);
    add(10, "figpdv: the three fit triples within 25 %", ok, t + seeds);
  }
  {
    const ProfileClaims& p = in.profiles;
    const bool have = p.temperature_base.size() == 2 && p.temperature_above.size() == 2 &&
                      p.density_peak_z.size() == 2;
    auto yn = [](bool b) { return b ? std::string("yes") : std::string("no"); };
    auto at = [](const std::vector<double>& v, std::size_t k) { return k < v.size() ? v[k] : kNaN; };
    const bool base = have && p.heavy_hotter_near_base();
    const bool high = have && p.light_hotter_high_up();
    const bool peak = have && p.light_peak_above_heavy();
    const bool ref = have && p.reference_lower_high_up();
    add(11,
        "figprofili: T2 > T1 at the base, T1 > T2 high up, light peak above heavy, "
        "reference lower high up",
        base && high && peak && ref,
        !have ? std::string("no full-compartment profiles")
              : "near the base T1/T2 " + significant(at(p.temperature_base, 0)) + "/" +
                    significant(at(p.temperature_base, 1)) + " erg (" + yn(base) + "); above h " +
                    significant(at(p.temperature_above, 0)) + "/" + significant(at(p.temperature_above, 1)) +
                    " erg (" + yn(high) + "; first bin with T1 > T2 at z " +
                    significant(p.temperature_crossover_z) + " cm); peaks at z " +
                    significant(at(p.density_peak_z, 0)) + "/" + significant(at(p.density_peak_z, 1)) + " cm (" +
                    yn(peak) + "); full/reference above h: n " +
                    significant(at(p.density_ratio_above, 0)) + "/" + significant(at(p.density_ratio_above, 1)) +
                    ", T " + significant(at(p.temperature_ratio_above, 0)) + "/" +
                    significant(at(p.temperature_ratio_above, 1)) + " (" + yn(ref) +
                    "); light share above h " + significant(p.light_fraction_above, 2) +
                    "; ln T(z) above h: slope " + significant(at(p.log_slope, 0), 2) + " +- " +
                    significant(at(p.log_slope_error, 0), 1) + " (light), " +
                    significant(at(p.log_slope, 1), 2) + " +- " + significant(at(p.log_slope_error, 1), 1) +
                    " (heavy) per cm; " + std::to_string(in.full_profiles.dropped) +
                    " species-bins with fewer than " + significant(in.full_profiles.min_passages) +
                    " passages dropped" + seeds);
  }
  {
    const EnergyClaims& e = in.energy;
    const KTReading literal{KTMu::kMassFraction, KTCount::kPerCollision};
    const KTReading per_collision{KTMu::kReducedMass, KTCount::kPerCollision};
    auto reading_text = [&](KTReading k) {
      return std::to_string(e.positive(k)) + " of " + std::to_string(e.qualifying) +
             ", rank correlation " + significant(e.spearman(k), 2);
    };
    add(12, "figdeltaE: dK1 > 0, growing as N~ falls",
        e.light_gains() && e.gain_grows_as_light_count_falls(),
        "dK1 > 0 in " + reading_text(e.reading) + " with N~ (eq. f21 with the reduced mass, like "
        "pairs per participant); as printed (mass fraction, per collision): " +
            reading_text(literal) + "; reduced mass, per collision: " + reading_text(per_collision) +
            seeds);
  }
  return items;
}

}  // namespace gran
