// The JSON forms of the analyses of core/ (residence, spectrum, regime,
// velocity fit), shared by `gransim analyze` (server/cli/cli_analyze.cpp) and the
// REST API (server/http/analysis_routes.cpp) so that both print the same fields.
// docs/analysis.md documents every field.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis/krouskop_talbot.h"
#include "core/analysis/occupation_series.h"
#include "core/analysis/regime.h"
#include "core/analysis/residence.h"
#include "core/analysis/spectrum.h"
#include "core/analysis/velocity_fit.h"
#include "server/io/json_reader.h"

namespace gran {

/// An array of json_number() (server/io/json_reader.h).
nlohmann::json json_numbers(const std::vector<double>& v);

/// Which signal of a two-compartment series is analysed.
struct SeriesPick {
  int species = 0;      ///< 0-based
  bool cycles = false;  ///< clock: driving periods instead of t
  double threshold = 0.8;
};

/// The series is never decided (no sample at the threshold): no hardened
/// signal to take a spectrum of.
class UndecidedSeriesError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// {"samples", "species" (1-based), "clock", "threshold"}.
nlohmann::json series_json(const OccupationSeries& series, const SeriesPick& pick);

/// The "fit" object of the residence analysis.
nlohmann::json exponential_fit_json(const ExponentialFit& fit);

/// The residence analysis (series_json() plus "analysis", "discard", "times",
/// "mean", "ci", "fit", "switches", "decided_fraction", "censored",
/// "histogram"), after dropping the leading `discard` fraction of the samples.
nlohmann::json residence_json(const OccupationSeries& series, const SeriesPick& pick,
                              double confidence, Censoring censoring, int bins,
                              double discard = 0.0);

struct SpectrumRequest {
  /// welch.segment = 0 chooses the segment from the data: the whole series
  /// for a deterministic model (the mean field: one limit cycle's period can
  /// exceed any fixed segment), else the longest power of two up to a
  /// quarter of the series that holds at least five mean residence times,
  /// else welch_psd's default.
  WelchOptions welch;
  bool deterministic = false;  ///< the series comes from the mean field
  double confidence = 0.95;
  Censoring censoring = Censoring::kLastRightCensored;
  std::uint64_t seed = 1;  ///< of the synthetic dichotomic signal
};

/// The spectrum analysis; throws UndecidedSeriesError when the series is
/// never decided, std::invalid_argument from the Welch estimate.
nlohmann::json spectrum_json(const OccupationSeries& series, const SeriesPick& pick,
                             const SpectrumRequest& request);

/// The regime analysis; `options.threshold` is taken from `pick`.
nlohmann::json regime_json(const OccupationSeries& series, const SeriesPick& pick,
                           SeriesRegimeOptions options);

/// "samples", "v_rms", "fit" and "histogram" of one rescaled distribution;
/// throws std::invalid_argument when fewer than 4 bins have min_count counts.
/// With at least kMinJackknifeBlocks time `blocks` (of looks_per_block looks
/// each), fit.errors are the block jackknife's (blocked_fit_errors) and
/// fit.poisson_errors the uncorrelated ones; fit.error_method says which
/// errors fit.errors are, and why.
nlohmann::json velocity_fit_json(const RescaledDistribution& dist, double min_count,
                                 const std::vector<Histogram>& blocks = {},
                                 double looks_per_block = 0.0);

/// One bin of dK against N~ (figdeltaE; `gransim reproduce --figure distribu`
/// and GET /api/sessions/{id}/analysis/energy): N_light_full, windows,
/// seconds, T1, T2 (erg), the rates M11, M12, M22 (per second), dE (the four
/// dE_mn) and dK1, dK2 in `reading`, and `readings`: dK1, dK2 in each of the
/// four readings of core/analysis/krouskop_talbot.h, keyed
/// "reduced_mass/per_participant" and so on.
nlohmann::json kt_bin_json(const KTBin& bin, KTReading reading);

/// The law fitted by velocity_fit_json(), as text.
extern const char* const kVelocityLawText;

}  // namespace gran
