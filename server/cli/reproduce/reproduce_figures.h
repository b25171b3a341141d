// gransim reproduce's figures: PNG plots (server/cli/reproduce/plots.h, gnuplot) of the
// typed results, laid out as the paper's panels so a reader can compare
// them by eye. Each returns the file name of the PNG written into `dir`
// (its .gp script beside it), or an empty string with `why` set when no
// picture could be drawn.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/meanfield/phase_diagram.h"
#include "server/cli/reproduce/fidelity_study.h"
#include "server/cli/reproduce/plots.h"
#include "server/cli/reproduce/reproduce_runs.h"

namespace gran {

struct FigureOut {
  std::string png;  ///< file name in dir, empty when not drawn
  std::string why;  ///< why not drawn (or a warning)
};

/// draw_figure (server/cli/reproduce/plots.h) as a FigureOut: the PNG's name, or why not.
FigureOut draw_figure_out(const Figure& figure, const std::filesystem::path& dir,
                          const std::string& stem);

/// A mean-field phase diagram's grid regimes and transition points.
PlotPanel mean_field_phase_panel(const PhaseDiagram& diagram, const std::string& title,
                                 bool mass_ratio_axis);

/// N1 and N2 in the left compartment against t/T, one panel per run (the
/// paper's panels4, panels4-freq, panels4dp layout: 2 x 2 for four runs).
FigureOut figure_occupation(const std::string& stem, const std::string& title,
                            const std::vector<const EdResult*>& runs,
                            const std::filesystem::path& dir);

/// distribu: A the occupation series, B the centre-of-mass x histogram.
FigureOut figure_distribu(const EdResult& run, const std::filesystem::path& dir);

/// figresidence: the residence-time histogram with its exponential fit, and
/// the spectrum of the hardened N2 beside the synthetic signal's.
FigureOut figure_residence(const EdResult& run, const std::filesystem::path& dir);

/// figpdv: v_x^rms P(v_x) against v_x/v_x^rms, full and empty, light and
/// heavy, with our fits, the paper's fits and a Gaussian.
FigureOut figure_velocities(const EdResult& run, const std::filesystem::path& dir);

/// figprofili: n(z) and T(z) of the full compartment, beside the
/// single-compartment reference when given.
FigureOut figure_profiles(const EdResult& run, const EdResult* reference,
                          const std::filesystem::path& dir);

/// figdeltaE: dK1 and dK2 against N~, eq. f21 with the reduced mass (the
/// default) and read literally.
FigureOut figure_energy(const EdResult& run, const std::filesystem::path& dir);

/// mft_solut: n of each species in the left compartment against t/tau_s.
FigureOut figure_mean_field(const std::vector<const MfResult*>& runs,
                            const std::filesystem::path& dir);

/// phase1 / phase2: the grid's regimes and the transition points.
FigureOut figure_phase(const PhaseResult& phase, const std::filesystem::path& dir);

/// The fidelity study: the calibration's cost against distribu's scale per
/// family, and the scan's score against drive.scale per model.
FigureOut figure_fidelity_study(const FidelityStudyResult& study, const std::filesystem::path& dir);

}  // namespace gran
