// The drive study (gransim reproduce --figure drive-study): which reading of
// the paper's drive reproduces Section V best, by the scorecard of
// core/analysis/scorecard.h.
//
// CANDIDATES. The waveform of the "symmetric sawtooth" (drive.waveform: the
// triangle, or the sawtooth that rises through the stroke and drops back),
// times the base's law (restitution.base_law: elastic, or the paper's
// alpha(Vn) "for all types of collision"), times the drive's scale
// (drive.scale: the base moves with half stroke scale * A):
//   printed      scale 1   A is half the stroke (base speed 4 A nu)
//   whole-stroke scale 1/2 A is the whole stroke (base speed 2 A nu)
//   fit-a        scale fitted on one printed number: the light grains' v_x^rms
//                in the full compartment of distribu, 38.29 cm/s (log-log
//                interpolation between the two scan scales that bracket it)
//   fit-b        the scale of the scan with the highest score (ties: the
//                middle of the longest run of best-scoring scales)
// and, for each, the two readings of distribu's caption: A = 0.8 sigma as
// printed, or A = 0.4 sigma (the erratum hypothesis, which makes distribu
// panels4-freq-B). Only scale * A enters the dynamics, so distribu read as
// 0.4 sigma at scale s is exactly the printed distribu at scale s/2, and the
// study runs it as that.
//
// THE CHOICE. The highest score wins; ties go to fewer changed numbers (a
// fitted scale is one, the erratum reading one more), then to the scale
// closer to 1. The winner is then scored again on seeds it was not chosen on.
//
// Runs are independent and go to a pool of `jobs` threads; every run is
// cached by (preset, waveform, law, scale, seed), so the candidates reuse the
// scan.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/edmd/config.h"
#include "core/analysis/scorecard.h"

namespace gran {

/// One family of the scan: a waveform and a base law, over a list of scales.
struct StudyFamily {
  Waveform waveform = Waveform::kTriangle;
  BaseLaw law = BaseLaw::kElastic;
  std::vector<double> scales;
};

struct DriveStudyOptions {
  std::filesystem::path out;          ///< output directory (created)
  std::filesystem::path presets_dir;  ///< empty: default_presets_dir()
  int jobs = 0;                       ///< 0: hardware_concurrency()
  double panel_cycles = 20000.0;      ///< each panel, snapshot and reference run
  double distribu_cycles = 300000.0;  ///< each distribu run
  std::vector<std::uint64_t> seeds = {1, 2, 3, 4};
  std::vector<std::uint64_t> validation_seeds = {101, 102, 103, 104};
  /// The scan: each family (waveform x base law) over its scales. Fine where
  /// a pilot scan found the bed between hot (symmetric) and frozen (no heavy
  /// grain crosses); coarse up to the printed 1.
  std::vector<StudyFamily> families = {
      {Waveform::kTriangle, BaseLaw::kElastic,
       {0.2, 0.25, 0.275, 0.3, 0.3125, 0.325, 0.3375, 0.35, 0.3625, 0.375, 0.4, 0.45, 0.5, 0.75,
        1.0}},
      {Waveform::kTriangle, BaseLaw::kVelocityDependent,
       {0.3, 0.35, 0.4, 0.425, 0.45, 0.475, 0.5, 0.55, 0.6, 0.75, 1.0}},
      // The sawtooth with alpha(Vn) on the base is left out: a pilot (panels4
      // B and D, 4 seeds) found no scale with B symmetric and D locked.
      {Waveform::kSawtooth, BaseLaw::kElastic, {0.3, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 1.0}},
  };
  /// Scored candidates of an earlier study (its drive_study.json) of families
  /// not run now, taken into the choice (e.g. one waveform per invocation).
  std::filesystem::path merge;
  bool progress = true;  ///< one stderr line per finished run
};

/// One scored reading of the drive.
struct DriveCandidate {
  std::string name;  ///< printed, whole-stroke, fit-a, fit-b (scan: "scan")
  Waveform waveform = Waveform::kTriangle;
  BaseLaw law = BaseLaw::kElastic;
  double scale = 1.0;
  bool distribu_erratum = false;  ///< distribu read with A = 0.4 sigma
  int changed_numbers = 0;        ///< fitted scale + erratum
  std::vector<std::uint64_t> seeds;
  std::vector<ScoreItem> items;
  int score = 0;
  double light_full_vx_rms = 0.0;  ///< distribu, cm/s (pooled)
};

struct DriveStudyResult {
  std::vector<DriveCandidate> scan;        ///< every family x scale x reading of distribu
  std::vector<DriveCandidate> candidates;  ///< the table of the choice
  int winner = -1;                         ///< index into candidates
  DriveCandidate validation;               ///< the winner on the validation seeds
  /// fit (a) per family (NaN when 38.29 cm/s is not bracketed by the scan).
  std::vector<double> fit_a;
  /// The (scale, light full v_x^rms) points fit (a) used, per family.
  std::vector<std::vector<std::pair<double, double>>> fit_a_points;
  int runs = 0;
  double wall_seconds = 0.0;
};

/// Runs the study and writes drive_study.json, drive_study_scan.csv and
/// drive_study.md into options.out. Throws std::invalid_argument on bad
/// options.
DriveStudyResult run_drive_study(const DriveStudyOptions& options);

/// The markdown report of a study (also written to drive_study.md).
std::string drive_study_markdown(const DriveStudyResult& result, const DriveStudyOptions& options);

}  // namespace gran
