// gransim reproduce --figure ed-phase1: the event-driven counterpart of the
// mean-field phase1 diagram. On a grid of m2/m1 (the heavy mass, the light
// one fixed) against R (varied through the box width Lx, eq. R), every point
// runs the panels4 preset at the default drive on several seeds, and each
// seed is labelled by the scorecard's rules (core/analysis/scorecard.h):
//   locked     localized (no switch after the transient, >= 90 % decided)
//   switching  at least two switches and >= 25 % decided
//   symmetric  equidistributed
//   partial    none of these (occasional excursions, a slow drift)
// A point takes the label of the majority of its seeds, "mixed" without one.
// It answers the paper's question whether the switching band opens only for
// large mass ratios, beside the mean-field phase1 diagram on the same axes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/meanfield/phase_diagram.h"
#include "core/analysis/scorecard.h"
#include "server/cli/reproduce/reproduce_figures.h"

namespace gran {

struct EdPhaseOptions {
  std::filesystem::path out;
  std::filesystem::path presets_dir;  ///< empty: default_presets_dir()
  int jobs = 1;
  bool progress = true;
  double cycles = 20000.0;
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  std::vector<double> mass_ratios = {1, 2, 3, 4, 6, 8, 10};
  /// Box widths in sigma: R from about 2.6 (240 sigma) to 130 (34 sigma).
  std::vector<double> widths_sigma = {240, 200, 160, 120, 100, 80, 68, 62, 50, 40, 34};
  std::string preset = "panels4-C";  ///< everything but m2 and Lx comes from it
  /// An earlier run's ed_phase1.json (gransim reproduce --merge): its points
  /// are taken instead of run, and the mean field and the figure are redone.
  std::filesystem::path reuse;
};

struct EdPhasePoint {
  double mass_ratio = 0.0, width_sigma = 0.0, R = 0.0;
  /// R at the drive as it acts (core/analysis/control_parameter.h), the axis
  /// of the map beside the mean field's R_MF; NaN from an earlier file without it.
  double R_effective = 0.0;
  std::vector<std::string> seed_labels;
  std::string label;  ///< the majority's, or "mixed"
  std::string error;
};

struct EdPhaseResult {
  EdPhaseOptions options;
  std::vector<EdPhasePoint> points;
  PhaseDiagram mean_field;  ///< phase1 on a 20 x 20 grid
  std::string mean_field_error;
  int runs = 0;
  double wall_seconds = 0.0;
};

/// The label of one seed's features (see the file comment).
std::string ed_phase_label(const PanelFeatures& features);

/// Runs the grid and writes ed_phase1.csv and ed_phase1.json into options.out.
EdPhaseResult run_ed_phase(const EdPhaseOptions& options);

/// The map beside the mean-field phase1: fig_ed_phase1.png.
FigureOut figure_ed_phase(const EdPhaseResult& result, const std::filesystem::path& dir);

/// The report's section.
std::string ed_phase_markdown(const EdPhaseResult& result);

}  // namespace gran
