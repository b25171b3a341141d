#include "server/io/analysis_json.h"

#include <cmath>
#include <string>

#include "core/util/format.h"

namespace gran {

using nlohmann::json;

const char* const kVelocityLawText =
    "f(u) = A / (exp(beta |u|^lambda) + exp(-beta |u|^lambda)), u = v_x / v_rms";

json json_numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(json_number(x));
  return a;
}

json series_json(const OccupationSeries& series, const SeriesPick& pick) {
  return {{"samples", series.size()},
          {"species", pick.species + 1},
          {"clock", pick.cycles ? "cycle" : "t"},
          {"threshold", pick.threshold}};
}

json exponential_fit_json(const ExponentialFit& f) {
  return {{"model", "exponential"},
          {"method", "maximum likelihood"},
          {"censoring", to_string(f.censoring)},
          {"complete", f.complete},
          {"exposure", json_number(f.exposure)},
          {"mean", json_number(f.mean)},
          {"std_error", json_number(f.std_error)},
          {"confidence", f.confidence},
          {"ci", {json_number(f.ci_lo), json_number(f.ci_hi)}},
          {"sample_mean", json_number(f.sample_mean)},
          {"cv", json_number(f.cv)}};
}

json residence_json(const OccupationSeries& series, const SeriesPick& pick, double confidence,
                    Censoring censoring, int bins, double discard) {
  const HardenedSignal h = harden(series, pick.species, pick.threshold, pick.cycles, discard);
  const auto iv = residence_intervals(h);
  const ExponentialFit fit = fit_exponential(iv, confidence, censoring);
  const std::vector<double> times = complete_times(iv);
  const Histogram hist = residence_histogram(times, bins);
  json j = series_json(series, pick);
  j["analysis"] = "residence";
  j["discard"] = discard;
  j["times"] = json_numbers(times);
  j["mean"] = json_number(fit.mean);
  j["ci"] = {json_number(fit.ci_lo), json_number(fit.ci_hi)};
  j["fit"] = exponential_fit_json(fit);
  j["switches"] = iv.empty() ? 0 : static_cast<int>(iv.size()) - 1;
  // The share of samples at or beyond the threshold: residence times mean
  // plateaus only when it is large (see docs/analysis.md).
  std::size_t decided = 0;
  for (Side s : h.instant) decided += s != Side::kUndecided;
  j["decided_fraction"] = h.instant.empty() ? 0.0 : static_cast<double>(decided) / h.instant.size();
  json cens = json::object();
  if (!iv.empty()) {
    cens["first"] = {{"side", to_string(iv.front().side)}, {"duration", iv.front().duration()}};
    if (iv.size() >= 2)
      cens["last"] = {{"side", to_string(iv.back().side)}, {"duration", iv.back().duration()}};
  }
  j["censored"] = cens;
  // Every stay on one side, in time order (the page marks them on its chart):
  // [start, end] on the analysis' clock; the first and the last are censored.
  json stays = json::array();
  for (const ResidenceInterval& r : iv) {
    stays.push_back({{"start", r.start},
                     {"end", r.end},
                     {"side", to_string(r.side)},
                     {"censored", r.censored_start || r.censored_end}});
  }
  j["intervals"] = stays;
  j["histogram"] = {
      {"lo", hist.lo},
      {"hi", hist.hi},
      {"counts", json_numbers(hist.counts)},
      {"expected", std::isfinite(fit.mean) ? json_numbers(exponential_expected_counts(
                                                 hist, static_cast<double>(times.size()), fit.mean))
                                           : json()}};
  return j;
}

json spectrum_json(const OccupationSeries& series, const SeriesPick& pick,
                   const SpectrumRequest& request) {
  const HardenedSignal h = harden(series, pick.species, pick.threshold, pick.cycles);
  if (h.first_decided >= h.t.size())
    throw UndecidedSeriesError(
        "the series is never decided (no sample has at least " + std::to_string(pick.threshold) +
        " of species " + std::to_string(pick.species + 1) + " on one side): no hardened signal");
  // The high level: the mean total count of the species.
  double total = 0.0;
  for (std::size_t i = 0; i < series.size(); ++i)
    total += series.count(i, 0, pick.species) + series.count(i, 1, pick.species);
  total /= static_cast<double>(series.size());
  const std::vector<double> x = hardened_values(h, total, 0.0);
  const std::vector<double> t(h.t.begin() + h.first_decided, h.t.end());
  const double dt = uniform_step(t);
  const ExponentialFit fit =
      fit_exponential(residence_intervals(h), request.confidence, request.censoring);
  WelchOptions w = request.welch;
  std::string segment_rule = "given";
  if (w.segment == 0) {
    if (request.deterministic) {
      w.segment = x.size();
      segment_rule = "the whole series (a deterministic model)";
    } else if (std::isfinite(fit.mean) && fit.mean > 0.0) {
      const double want = 5.0 * fit.mean / dt;  // samples in five mean residence times
      std::size_t L = 16;
      while (2 * L <= x.size() / 4) L *= 2;
      if (static_cast<double>(L) >= want) {
        while (L / 2 >= 16 && static_cast<double>(L / 2) >= want) L /= 2;
        w.segment = std::min(L, x.size());
        segment_rule = "the shortest power of two holding five mean residence times";
      } else {
        w.segment = L;
        segment_rule = "a quarter of the series (fewer than five mean residence times fit)";
      }
    } else {
      segment_rule = "the default (the largest power of two <= n/8)";
    }
  }
  const Spectrum sp = welch_psd(x, dt, w);
  json j = series_json(series, pick);
  j["analysis"] = "spectrum";
  j["signal"] = {{"what", "hardened occupation of the species in the left compartment"},
                 {"high", total},
                 {"low", 0.0},
                 {"samples", x.size()}};
  j["normalisation"] = "one-sided PSD, sum(psd) * df = mean square of the (mean-removed) signal";
  j["dt"] = dt;
  j["df"] = sp.df;
  j["segment"] = sp.segment;
  j["segment_rule"] = segment_rule;
  j["segments"] = sp.segments;
  j["window"] = to_string(w.window);
  j["overlap"] = w.overlap;
  j["f"] = json_numbers(sp.f);
  j["psd"] = json_numbers(sp.psd);
  j["total_power"] = total_power(sp);
  j["mean_residence"] = json_number(fit.mean);
  if (std::isfinite(fit.mean)) {
    const std::uint64_t seed = request.seed;
    const Spectrum syn =
        welch_psd(synthetic_dichotomic(x.size(), dt, fit.mean, 0.0, total, seed), dt, w);
    std::vector<double> lor(sp.f.size()), lor_dt(sp.f.size());
    for (std::size_t k = 0; k < sp.f.size(); ++k) {
      lor[k] = telegraph_lorentzian(sp.f[k], total, fit.mean);
      lor_dt[k] = telegraph_sampled_psd(sp.f[k], total, fit.mean, dt);
    }
    j["synthetic"] = {{"seed", seed}, {"mean_residence", fit.mean}, {"psd", json_numbers(syn.psd)}};
    j["lorentzian"] = {{"formula", "Delta^2 tau_c / (1 + (2 pi f tau_c)^2), tau_c = mean/2"},
                       {"delta", total},
                       {"tau_c", fit.mean / 2},
                       {"psd", json_numbers(lor)},
                       {"psd_sampled", json_numbers(lor_dt)}};
  } else {
    j["synthetic"] = nullptr;
    j["lorentzian"] = nullptr;
  }
  return j;
}

json regime_json(const OccupationSeries& series, const SeriesPick& pick,
                 SeriesRegimeOptions options) {
  options.threshold = pick.threshold;
  const SeriesRegime r = classify_regime(series, pick.species, options, pick.cycles);
  json j = series_json(series, pick);
  j["analysis"] = "regime";
  j["regime"] = to_string(r.regime);
  j["confidence"] = r.confidence;
  j["reason"] = r.reason;
  j["features"] = {{"samples_analysed", r.samples},
                   {"discard", options.discard},
                   {"mean_x", r.mean},
                   {"std_x", r.std_dev},
                   {"decided_fraction", r.decided_fraction},
                   {"switches", r.switches},
                   {"residence_cv", json_number(r.residence_cv)},
                   {"residence_mean", json_number(r.residence_mean)},
                   {"peak_ratio", json_number(r.peak_ratio)},
                   {"peak_ratio_whole", json_number(r.peak_ratio_whole)},
                   {"peak_frequency", r.peak_frequency}};
  return j;
}

json velocity_fit_json(const RescaledDistribution& d, double min_count,
                       const std::vector<Histogram>& blocks, double looks_per_block) {
  const VelocityFit f = fit_velocity_law(d, VelocityLaw{}, min_count);
  std::vector<double> model(d.u.size());
  for (std::size_t k = 0; k < d.u.size(); ++k) model[k] = f.law(d.u[k]);
  json cov = json::array();
  for (const auto& row : f.covariance)
    cov.push_back({json_number(row[0]), json_number(row[1]), json_number(row[2])});
  json j;
  j["samples"] = d.samples;
  j["v_rms"] = d.v_rms;
  j["fit"] = {{"A", f.law.A},
              {"beta", f.law.beta},
              {"lambda", f.law.lambda},
              {"errors",
               {{"A", json_number(f.A_err)},
                {"beta", json_number(f.beta_err)},
                {"lambda", json_number(f.lambda_err)}}},
              {"covariance", cov},
              {"chi2", f.chi2},
              {"dof", f.dof},
              {"chi2_per_dof", f.dof > 0 ? json_number(f.chi2 / f.dof) : json()},
              {"bins_used", f.bins_used},
              {"converged", f.converged},
              {"status", f.status}};
  json& fit = j["fit"];
  fit["poisson_errors"] = fit["errors"];
  if (blocks.size() >= static_cast<std::size_t>(kMinJackknifeBlocks)) {
    try {
      const BlockedErrors b = blocked_fit_errors(blocks, looks_per_block, VelocityLaw{}, min_count);
      json levels = json::array();
      for (const BlockLevel& l : b.levels) {
        levels.push_back({{"blocks", l.blocks},
                          {"looks_per_block", l.looks_per_block},
                          {"errors",
                           {{"A", json_number(l.A_err)},
                            {"beta", json_number(l.beta_err)},
                            {"lambda", json_number(l.lambda_err)}}}});
      }
      fit["errors"] = {{"A", json_number(b.A_err)},
                       {"beta", json_number(b.beta_err)},
                       {"lambda", json_number(b.lambda_err)}};
      fit["blocking"] = {{"levels", levels}, {"plateau", b.plateau}};
      fit["error_method"] =
          "block jackknife over " + std::to_string(b.levels.back().blocks) + " time blocks of " +
          shortest(b.levels.back().looks_per_block) + " looks" +
          (b.plateau ? "" : "; the errors still grow with the block length, so they are a lower "
                            "bound: run longer");
    } catch (const std::invalid_argument& e) {
      fit["error_method"] = std::string("Poisson, correlations ignored (the block jackknife "
                                        "failed: ") + e.what() + ")";
    }
  } else {
    fit["error_method"] =
        "Poisson, correlations ignored: the block jackknife needs " +
        std::to_string(kMinJackknifeBlocks) + " time blocks, the run has " +
        std::to_string(blocks.size()) +
        " (a run of 8 looks or more has them, unless its state was saved by a build without them)";
  }
  j["histogram"] = {{"du", d.du},
                    {"u", json_numbers(d.u)},
                    {"density", json_numbers(d.density)},
                    {"error", json_numbers(d.error)},
                    {"model", json_numbers(model)}};
  return j;
}

json kt_bin_json(const KTBin& b, KTReading reading) {
  const KTBalance& k = b.balance(reading);
  json readings = json::object();
  for (KTMu mu : {KTMu::kReducedMass, KTMu::kMassFraction}) {
    for (KTCount count : {KTCount::kPerParticipant, KTCount::kPerCollision}) {
      const KTBalance& r = b.balance({mu, count});
      readings[to_string(KTReading{mu, count})] = {{"dK1", json_number(r.dK1)},
                                                   {"dK2", json_number(r.dK2)}};
    }
  }
  return {{"N_light_full", b.light},
          {"windows", b.samples},
          {"seconds", b.duration},
          {"T1", json_number(b.T1)},
          {"T2", json_number(b.T2)},
          {"M11", b.M11},
          {"M12", b.M12},
          {"M22", b.M22},
          {"dE",
           {{"11", json_number(k.dE11)},
            {"12", json_number(k.dE12)},
            {"21", json_number(k.dE21)},
            {"22", json_number(k.dE22)}}},
          {"dK1", json_number(k.dK1)},
          {"dK2", json_number(k.dK2)},
          {"readings", readings}};
}

}  // namespace gran
