// gransim reproduce's runners: one event-driven run, one mean-field run, one
// phase diagram, each returning a typed result (and writing its data files:
// CSV series, a JSON summary, PNG snapshots). The figures
// (server/cli/reproduce/reproduce_figures.h) and the report (server/cli/reproduce/reproduce_report.h)
// read these results; nothing is parsed back from the files.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/edmd/config.h"
#include "core/analysis/distribu_analysis.h"
#include "core/meanfield/mean_field_analysis.h"
#include "core/analysis/occupation_series.h"
#include "core/meanfield/phase_diagram.h"
#include "core/analysis/regime.h"
#include "core/analysis/residence.h"
#include "core/analysis/scorecard.h"
#include "core/analysis/spectrum.h"
#include "core/util/format.h"
#include "server/io/presets.h"
#include "server/cli/reproduce/reproduce.h"

namespace gran {

inline constexpr double kReproNaN = std::numeric_limits<double>::quiet_NaN();

/// One event-driven run of the report.
struct EdSpec {
  std::string figure;  ///< the figure it belongs to
  std::string stem;    ///< output file stem
  std::string preset;
  std::vector<std::string> sets;  ///< --set style assignments (after the options')
  std::string variant;            ///< human label of the change from the preset ("" for none)
  double cycles = 0.0;
  int pngs = 1;            ///< snapshots evenly spread over the run (the last at the end)
  bool distribu = false;   ///< full/empty windows, residence, spectra, ...
  bool reference = false;  ///< the single-compartment reference of distribu
};

/// The hardened N2(t)'s spectrum beside the synthetic dichotomic signal's
/// (figresidence's inset).
struct SpectrumComparison {
  bool ok = false;
  std::string why;  ///< when not ok
  Spectrum hardened, synthetic;
  std::vector<double> lorentzian;  ///< telegraph_sampled_psd at hardened.f
  /// Mean of ln(P_hardened / P_synthetic) over the 32 lowest non-zero bins.
  double mean_log_ratio_low_f = kReproNaN;
};

/// distribu's measurements (Section V) on one run.
struct DistribuResult {
  FullEmptyRecord record;  ///< kept for pooling seeds (the scorecard)
  std::vector<ResidenceInterval> intervals;
  ResidenceStats residence;
  SpectrumComparison spectrum;
  Histogram com;  ///< centre-of-mass x histogram
  bool com_ok = false;
  CentreOfMassShape com_shape;
  VelocityMeasures velocities;
  ProfileEstimate full_profiles;
  EnergyClaims energy;
  int windows_full = 0, windows_split = 0;
};

struct EdResult {
  EdSpec spec;
  SimConfig config;
  std::string paper;
  double R = kReproNaN;            ///< eq. R at the printed amplitude (the caption's)
  double R_effective = kReproNaN;  ///< eq. R at the drive as it acts (control_parameter.h)
  std::uint64_t seed = 0;
  std::uint64_t events = 0;
  double cycles_done = 0.0;
  double wall = 0.0;
  std::string error;
  OccupationSeries series;
  bool regime_ok = false;
  SeriesRegime regime;
  std::string regime_error;
  bool features_ok = false;
  PanelFeatures features;  ///< the scorecard's (core/analysis/scorecard.h)
  std::vector<double> temperature;  ///< per species, whole box
  std::vector<double> vx_rms;       ///< per species, whole box
  double light_left_mean = kReproNaN, heavy_left_mean = kReproNaN;
  /// Net changes of the left counts summed over samples, per 1000 cycles
  /// (a lower bound of the barrier crossings): ~0 means a frozen population.
  double light_moves = kReproNaN, heavy_moves = kReproNaN;
  bool has_distribu = false;
  DistribuResult distribu;
  ProfileRecord reference_profiles;  ///< the reference: its one compartment, window by window
};

/// Runs spec and writes STEM_series.csv, STEM.json, STEM.png (and
/// STEM_k.png snapshots, distribu's CSVs) into opt.out.
EdResult run_ed(const EdSpec& spec, const PresetStore& store, const ReproduceOptions& opt);

struct MfSpec {
  std::string figure;
  std::string stem;
  std::string preset;
  std::vector<std::string> sets;
  std::string variant;
  double R = kReproNaN;
  double mass_ratio = kReproNaN;  ///< regime-axis points: the event-driven run's m2/m1
  bool write_series = true;
};

struct MfResult {
  MfSpec spec;
  std::string paper;
  double R_MF = kReproNaN;
  std::string regime;
  bool converged = false;
  double period = 0.0, amplitude = 0.0, t_end = 0.0;
  double wall = 0.0;
  std::string error;
  int compartments = 0, species = 0;
  /// t, then n[a][mu], then T[a][mu] per output step (when write_series).
  std::vector<std::vector<double>> rows;
};

MfResult run_mf(const MfSpec& spec, const PresetStore& store, const ReproduceOptions& opt);

struct PhaseResult {
  std::string name;
  std::string paper;
  int nx = 0, ny = 0, runs = 0;
  double wall = 0.0;
  std::string error;
  PhaseDiagram diagram;
  bool mass_ratio_axis = true;          ///< false: N2/N
  std::vector<std::string> statements;  ///< measured statements for the report
  std::vector<std::string> verdicts;
};

PhaseResult run_phase(const std::string& name, const PresetStore& store,
                      const ReproduceOptions& opt, int threads);



/// Writes `text` to `path` atomically (server/io/atomic_file.h); throws
/// std::runtime_error naming the path.
void repro_write_text(const std::filesystem::path& path, const std::string& text);

/// CSV with a header line and rows of numbers (NaN written empty).
void repro_write_csv(const std::filesystem::path& path, const std::string& header,
                     const std::vector<std::vector<double>>& rows);

}  // namespace gran
