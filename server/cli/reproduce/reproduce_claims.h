// The presets' claims, written by the measurement that backs them: from the
// scorecard of a `gransim reproduce` run (core/analysis/scorecard.h), each
// preset's "reproduces" list, one entry per claim of the paper about it:
//   claim        the paper's words, short
//   ours         "yes" or "no" (the scorecard's rule on the seeds), "not
//                judged" (reported only: panels4-C's light-first count) or
//                "calibration target" (figpdv's speeds, which the drive's
//                scale was fitted to)
//   measured     what was measured, with its numbers
//   measured_by  {command, commit, seeds, drive}: the command line, the
//                source's commit (git, "+dirty" with uncommitted changes;
//                "unknown" outside a checkout), the seeds pooled, and the
//                preset's drive when it was measured.
// gransim reproduce --write-claims puts them into the preset files and
// DIR/claims.json; the committed copy (docs/figures/claims.json) is the
// report a test holds the presets to (tests/io/presets_test.cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis/scorecard.h"
#include "server/cli/reproduce/reproduce_runs.h"

namespace gran {

/// Who measured the claims.
struct ClaimsSource {
  std::string command;
  std::string commit;
  std::vector<std::uint64_t> seeds;
  /// preset name -> its drive block (server/io/config_json.h, drive_json).
  std::map<std::string, nlohmann::json> drives;
};

/// preset name -> its claims (without measured_by), for every preset the
/// scorecard judges.
std::map<std::string, nlohmann::ordered_json> preset_claims(const ScorecardInput& input,
                                                            const std::vector<ScoreItem>& items,
                                                            const ScoreRules& rules = {});

/// The mean field's claims (mft_solut-A..D, phase1, phase2) from the
/// mean-field runs of the same reproduction: each panel's regime against the
/// paper's (and C's period against B's), each phase diagram's verdicts.
/// Runs with an error or not run give no claim.
void add_mean_field_claims(std::map<std::string, nlohmann::ordered_json>& claims,
                           const std::vector<MfResult>& panels,
                           const std::vector<PhaseResult>& phases);

/// The regime the paper reports for a mft_solut panel ("" for another stem).
std::string paper_mean_field_regime(const std::string& stem);

/// The git commit of the checkout holding `dir` ("+dirty" when it has
/// uncommitted changes to tracked files), or "unknown".
std::string source_commit(const std::filesystem::path& dir);

/// Writes each preset's claims with `source` into PRESETS/NAME.json (its
/// other keys and their order kept), all of them into OUT/claims.json, and
/// the same as a markdown table into OUT/claims.md.
void write_claims(const std::map<std::string, nlohmann::ordered_json>& claims,
                  const ClaimsSource& source, const std::filesystem::path& presets_dir,
                  const std::filesystem::path& out);

}  // namespace gran
