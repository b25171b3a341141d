// The fidelity study (gransim reproduce --figure fidelity-study): which
// reading of the paper's drive reproduces Section V, judged so that a referee
// can accept it. The paper's printed numbers calibrate, its claims validate,
// and the two never mix (docs/reproduction.md).
//
// MODELS. A family is a waveform (drive.waveform: the triangle, the text's
// "symmetric sawtooth"; or the asymmetric sawtooth, which rises through the
// stroke and drops back) and a base law (restitution.base_law: elastic, or
// the paper's alpha(Vn) "for all types of collision"). A model is a family
// and a reading of distribu's caption (A = 0.8 sigma as printed, or 0.4
// sigma, our conjecture), with one drive.scale (the base moves with half
// stroke scale * A).
//
// 1. CALIBRATION, per family, on the calibration seeds: distribu at its
//    caption's A = 0.8 sigma is run at a ladder of scales d (refined around
//    the best), and d* is fitted to figpdv's four v_x^rms by least squares of
//    the log ratios (core/analysis/calibration.h). Only scale * A enters the
//    dynamics, so the model reading 0.8 sigma has scale d* and the model
//    reading 0.4 sigma scale 2 d*; both then run distribu at the same half
//    stroke and share its calibration. The four speeds are the calibration's
//    targets: reported with their residuals, never scored.
// 2. VALIDATION, per model at its fitted scale and for the null baseline
//    (the printed reading: triangle, scale 1, elastic base, distribu at 0.8
//    sigma, nothing fitted), on validation seeds that neither the
//    calibration nor the scan used (checked, and recorded in the result):
//    every panel of the scorecard (core/analysis/scorecard.h) and distribu
//    with its single-compartment reference, at the run lengths of `gransim
//    reproduce` (panels 1e5 cycles, snapshot 2e4, distribu and its reference
//    3e5). The score counts the scored items (item 9, the calibration
//    target, is not).
// 3. SENSITIVITY (optional, the scan): every family and reading on a ladder
//    of scales, on the scan seeds; each model's best score there is
//    "fitted to the scorecard", reported, never the headline.
//
// THE CHOICE. The highest validation score; on a tie fewer departures from
// the text (server/io/config_json.h, drive_departures: a fitted scale, the
// asymmetric waveform, distribu's A = 0.4 sigma), then the triangle, then the
// smaller calibration cost (sum of the squared log residuals on the
// validation seeds).
//
// Runs are independent and cached by what changes their dynamics (preset,
// waveform, base law, half stroke, seed, length); each batch is a sweep in
// OUT/fidelity_study_runs/batch-NN, so a killed study resumes and `mpirun`
// spreads it (server/cli/reproduce/reproduce_sweep.h).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/analysis/calibration.h"
#include "core/analysis/scorecard.h"
#include "core/edmd/config.h"

namespace gran {

struct StudyFamily {
  Waveform waveform = Waveform::kTriangle;
  BaseLaw law = BaseLaw::kElastic;
};

/// "triangle/elastic" and so on.
std::string family_name(const StudyFamily& family);

struct StudyModel {
  StudyFamily family;
  bool distribu_conjecture = false;  ///< distribu at A = 0.4 sigma, not the caption's 0.8
  double scale = 1.0;                ///< drive.scale of every preset
  bool null_baseline = false;        ///< the printed reading: nothing fitted
  /// "triangle/elastic, distribu 0.4 sigma" or "printed reading (null)".
  std::string name() const;
};

struct FamilyCalibration {
  StudyFamily family;
  /// distribu at 0.8 sigma: the scale d and the four speeds pooled over the
  /// calibration seeds (full light, full heavy, empty light, empty heavy).
  std::vector<CalibrationPoint> points;
  CalibrationFit fit;
  CalibrationPoint at_fit;  ///< measured at fit.scale (speeds NaN when not run)
  double cost = 0.0;        ///< calibration_cost at the fit
};

struct ScoredModel {
  StudyModel model;
  std::vector<std::string> departures;  ///< drive_departures of the model's distribu
  std::vector<std::uint64_t> seeds;
  std::vector<ScoreItem> items;
  int score = 0;   ///< scored items passed
  int scored = 0;  ///< scored items
  std::array<double, 4> speeds{};  ///< figpdv's v_x^rms on these seeds, cm/s
  double cost = 0.0;               ///< calibration_cost of `speeds`
  /// R_effective / R_caption of the panels (core/analysis/control_parameter.h).
  double R_effective_factor = 0.0;
};

struct FidelityStudyOptions {
  std::filesystem::path out;          ///< output directory (created)
  std::filesystem::path presets_dir;  ///< empty: default_presets_dir()
  int jobs = 0;                       ///< 0: hardware_concurrency()
  bool progress = true;
  std::vector<std::uint64_t> calibration_seeds = {1, 2};
  std::vector<std::uint64_t> scan_seeds = {1, 2, 3, 4};
  std::vector<std::uint64_t> validation_seeds = {101, 102, 103, 104};
  double calibration_cycles = 100000.0;  ///< each calibration run of distribu
  double panel_cycles = 100000.0;        ///< each panel
  double snapshot_cycles = 20000.0;
  double distribu_cycles = 300000.0;  ///< distribu and its reference
  std::vector<StudyFamily> families = {{Waveform::kTriangle, BaseLaw::kElastic},
                                       {Waveform::kTriangle, BaseLaw::kVelocityDependent},
                                       {Waveform::kSawtooth, BaseLaw::kElastic},
                                       {Waveform::kSawtooth, BaseLaw::kVelocityDependent}};
  /// The first ladder of distribu scales, and how many times it is refined
  /// around its best point (each round halves the step in ln d).
  std::vector<double> calibration_scales = {0.1, 0.141, 0.2, 0.283, 0.4, 0.566};
  int calibration_rounds = 3;
  /// The sensitivity scan's scales (empty: no scan).
  /// A ladder of factors sqrt 2 up to the printed 1, so that a model reading
  /// distribu as 0.4 sigma (half the scale) reuses the distribu runs of the
  /// scales from 0.5 up. 5 scales x 8 models x (13 panels + distribu and its
  /// reference) x 4 seeds: about 2 h on 2 cores.
  std::vector<double> scan_scales = {0.25, 0.3536, 0.5, 0.7071, 1.0};
};

struct FidelityStudyResult {
  std::vector<FamilyCalibration> calibrations;  ///< one per family
  /// The calibrated models (two per family with a fit), then the null baseline.
  std::vector<ScoredModel> validation;
  int winner = -1;  ///< index into validation
  std::vector<ScoredModel> scan;  ///< the sensitivity scan, on the scan seeds
  /// Every seed a calibration or scan run used; disjoint from the validation
  /// seeds (run_fidelity_study throws std::logic_error otherwise).
  std::vector<std::uint64_t> fit_seeds;
  int runs = 0;
  double wall_seconds = 0.0;
};

/// The choice: does `a` beat `b` (see the file comment)?
bool better_model(const ScoredModel& a, const ScoredModel& b);

/// Runs the study and writes fidelity_study.json, fidelity_scan.csv and
/// fidelity_study.md into options.out. Throws std::invalid_argument on bad
/// options, among them validation seeds that the calibration or the scan uses.
FidelityStudyResult run_fidelity_study(const FidelityStudyOptions& options);

/// The markdown report of a study (also written to fidelity_study.md).
std::string fidelity_study_markdown(const FidelityStudyResult& result,
                                    const FidelityStudyOptions& options);

}  // namespace gran
