// gransim reproduce: runs the paper's presets (event-driven and mean-field),
// writes the data of every curve of each figure as CSV and JSON, a PNG
// snapshot of each event-driven run, each figure as a PNG plot with its
// gnuplot script (fig_*.png, fig_*.gp), and DIR/report.md setting the
// paper's statement beside our measured value and the scorecard of
// core/analysis/scorecard.h, with run lengths and seeds.
//
// Figures (names accepted by --figure; a panel preset such as panels4-C is
// accepted too and runs that panel alone):
//   snapshot, panels4, panels4-freq, panels4dp     occupation series + PNG
//   distribu       series, centre-of-mass histogram, residence times + fit,
//                  spectra, v_x distributions (full/empty), profiles beside a
//                  single-compartment reference, dK1/dK2 against N~
//   mft_solut      mean-field series + regime/period (A..D)
//   phase1, phase2 mean-field phase diagrams (grid + transition lines)
//   drive-variants not a paper figure: panels4-C and -D with the sawtooth and
//                  the sine waveform, a base restitution of 0.8 and alpha(Vn)
//                  on the base
//   regime-axis    event-driven and mean-field labels (core/analysis/regime.h) on one
//                  R axis (runs mean-field points at the event-driven R's)
// and, not in --all (long):
//   fidelity-study the drive calibrated on the paper's numbers and validated
//                  on its claims (server/cli/reproduce/fidelity_study.h)
//   ed-phase1      the event-driven regime map, m2/m1 against R, beside the
//                  mean-field phase1 (server/cli/reproduce/ed_phase.h)
//
// "full" compartment (distribu): the run is cut into windows of
// `window_cycles`; in each window the compartment holding most heavy grains
// (by the mean of the window's samples) is "full", the other "empty"; the
// window's increments of the velocity histograms, profiles and collision
// counts go to that side. Windows where the heavy grains are split evenly go
// to neither.
//
// Single-compartment reference (distribu): compartments = 1 with the same N
// in a box of width Lx/2, the width of the full compartment, so that the
// number per unit width is the same as in a full compartment holding every
// grain. It runs as long as distribu.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace gran {

struct ReproduceOptions {
  std::vector<std::string> figures;   ///< figure or panel names (see above)
  std::optional<double> cycles;       ///< run length of every event-driven run
  /// drive.scale and restitution.base_law of every ED run (unset: the presets')
  std::optional<double> drive_scale;
  std::string base_law;
  std::optional<std::uint64_t> seed;  ///< overrides the presets' seeds
  std::filesystem::path out;          ///< output directory (created)
  std::filesystem::path presets_dir;  ///< empty: default_presets_dir()
  /// Seeds of every paper panel (each panel runs once per seed; the first
  /// keeps the plain file stem); empty: the presets' seed. The drive study
  /// and ed-phase1 use them as their seeds.
  std::vector<std::uint64_t> seeds;
  /// The command line, as the claims' measured_by records it.
  std::string command_line;
  // fidelity-study only (empty: the study's defaults,
  // server/cli/reproduce/fidelity_study.h); --seeds are its scan seeds.
  std::vector<double> study_scales;          ///< the scan's scales
  std::vector<std::string> study_laws;       ///< restitution.base_law names
  std::vector<std::string> study_waveforms;  ///< drive.waveform names
  std::vector<std::uint64_t> study_calibration_seeds;
  std::vector<std::uint64_t> study_validation_seeds;
  /// ed-phase1: an earlier ed_phase1.json, redrawn instead of run.
  std::filesystem::path study_merge;
  double window_cycles = 20.0;        ///< distribu: window of the full/empty split
  int jobs = 0;                       ///< worker threads; 0: hardware_concurrency()
  int phase_nx = 0, phase_ny = 0;     ///< phase grid; 0: the default (20 x 20)
  /// The printed reading of the drive on every ED run: triangle, scale 1,
  /// elastic base, and a caption's amplitude_printed (distribu's 0.8 sigma).
  bool printed = false;
  bool progress = true;               ///< one stderr line per finished run
  /// Write each judged preset's claims ("reproduces") from the scorecard
  /// into its file in presets_dir (or the default), and DIR/claims.json
  /// (server/cli/reproduce/reproduce_claims.h). Needs every panel and distribu.
  bool write_claims = false;
  bool study_no_scan = false;                ///< --scales none
};

/// The figure names of --all, in report order.
std::vector<std::string> reproduce_all_figures();
/// Figures accepted by --figure but not run by --all (long: fidelity-study,
/// ed-phase1).
std::vector<std::string> reproduce_extra_figures();

/// Default run length (cycles) of an event-driven figure or panel.
double default_cycles(const std::string& figure);

struct ReproduceSummary {
  double wall_seconds = 0.0;
  double ed_cycles = 0.0;       ///< driving cycles simulated over all ED runs
  std::uint64_t ed_events = 0;  ///< events over all ED runs
  double ed_cpu_seconds = 0.0;  ///< sum of the ED runs' wall times (thread time)
  int runs = 0;
  int failed = 0;
  std::filesystem::path report;  ///< DIR/report.md
  std::vector<std::string> figure_warnings;  ///< figures not drawn, and why
};

/// Runs the figures and writes everything under options.out. Throws
/// std::invalid_argument naming an unknown figure or a bad option.
ReproduceSummary run_reproduction(const ReproduceOptions& options);

}  // namespace gran
