// gransim reproduce's report: DIR/report.md from the typed results of the
// runners (server/cli/reproduce/reproduce_runs.h), the figures drawn of them
// (server/cli/reproduce/reproduce_figures.h), the scorecard at the presets' drive
// (core/analysis/scorecard.h) and the fidelity study (server/cli/reproduce/fidelity_study.h).
#pragma once

#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/analysis/scorecard.h"
#include "server/cli/reproduce/ed_phase.h"
#include "server/cli/reproduce/reproduce.h"
#include "server/cli/reproduce/reproduce_figures.h"
#include "server/cli/reproduce/reproduce_runs.h"

namespace gran {

struct ReproductionResults {
  std::vector<std::string> figures;        ///< whole figures, in catalogue order
  std::vector<std::string> single_panels;  ///< e.g. panels4-C
  std::vector<std::uint64_t> seeds;        ///< the paper panels' seeds (empty: the presets')
  int jobs = 1;
  std::vector<EdResult> ed;
  std::vector<MfResult> mf;
  std::vector<PhaseResult> phases;
  std::vector<MfResult> axis_mf;  ///< regime-axis: mean-field points at the ED R's
  std::optional<FidelityStudyResult> study;
  FidelityStudyOptions study_options;
  std::optional<EdPhaseResult> ed_phase;
  /// The scorecard on the paper panels at the presets' drive (when every
  /// panel it judges was run), and the seeds it pooled.
  std::optional<std::vector<ScoreItem>> scorecard;
  std::map<std::string, FigureOut> drawn;  ///< figure key -> PNG or why not
  ReproduceSummary summary;
};

/// Sections of the report, one per kind of figure; the figure table
/// (server/cli/reproduce/figure_table.h) calls them in its order.
/// The runs of `figure`, one table row each, under "## title".
void report_ed_figure(std::ostringstream& md, const ReproductionResults& res,
                      const std::string& figure, const std::string& title);
/// distribu and its analyses (figresidence, figpdv, figprofili, figdeltaE).
void report_distribu(std::ostringstream& md, const ReproductionResults& res);
void report_fidelity_study(std::ostringstream& md, const ReproductionResults& res);
void report_ed_phase(std::ostringstream& md, const ReproductionResults& res);
/// The mean-field panels of `figure` (mft_solut).
void report_mean_field(std::ostringstream& md, const ReproductionResults& res,
                       const std::string& figure, const std::string& title);
/// The phase diagram `name` (phase1, phase2).
void report_phase(std::ostringstream& md, const ReproductionResults& res, const std::string& name);
void report_regime_axis(std::ostringstream& md, const ReproductionResults& res);

/// The paper's statement beside ours, figure by figure.
std::string reproduction_markdown(const ReproductionResults& results,
                                  const ReproduceOptions& options);

}  // namespace gran
