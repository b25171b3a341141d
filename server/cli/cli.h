// gransim: the batch command line. Each subcommand lives in its own
// server/cli/cli_<name>.cpp and is listed in kCommands (gransim_main.cpp).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/io/usage_error.h"
#include "server/sweep/run_loop.h"

namespace gran {

/// A subcommand's entry point: args exclude "gransim" and the command name.
/// Returns the process exit code (0 ok, 1 run failure, 2 usage error).
using CommandMain = int (*)(const std::vector<std::string>& args);

struct Command {
  const char* name;
  const char* summary;
  CommandMain main;
};


// --- The model document of run, meanfield and phase (server/cli/cli_model.cpp) ---

/// Where a subcommand's model document comes from: --preset NAME or
/// --config FILE.json, then the --set key.path=value overrides in order.
struct ModelArgs {
  std::optional<std::string> preset, config;
  std::vector<std::string> sets;
  /// How many of --preset and --config were given.
  int sources() const { return preset.has_value() + config.has_value(); }
};

/// The value of the flag being read: the next argument, or UsageError
/// "FLAG needs a value" with the usage when there is none.
using ArgValue = std::function<std::string()>;
/// A subcommand's own flags: takes `flag` (reading its value with value())
/// and returns true, or returns false for a flag it does not know.
using FlagHandler = std::function<bool(const std::string& flag, const ArgValue& value)>;

/// Reads a subcommand's arguments: --help / -h prints `usage` to stdout and
/// returns false (the command exits 0); --preset, --config and --set fill
/// `model`; every other argument goes to `flag`, and one it refuses is a
/// UsageError "unknown argument 'X'" with the usage.
bool parse_command_args(const std::vector<std::string>& args, const char* usage, ModelArgs& model,
                        const FlagHandler& flag);

/// Loads the document of `model`: exactly one of --preset, --config (else
/// UsageError), its "model" checked against `kind` ("edmd": absent or
/// "edmd"; "meanfield": must be "meanfield"; else FieldError "model"), then
/// the --set overrides applied (FieldError naming a malformed path).
nlohmann::json load_model_document(const ModelArgs& model, const std::string& kind);


// --- Flag values shared by the subcommands (server/cli/cli_args.cpp) ---
// Each throws UsageError "FLAG = TEXT: allowed ..." for a value it refuses.

/// A finite number, > 0 when `positive`, else >= 0.
double parse_number(const std::string& flag, const std::string& text, bool positive);
/// A non-negative integer (a seed, an event count).
std::uint64_t parse_count(const std::string& flag, const std::string& text);
/// An integer in [lo, hi].
int parse_int(const std::string& flag, const std::string& text, int lo, int hi);
/// "S0:S1" (inclusive, at most 1000 seeds) or a single seed S.
std::vector<std::uint64_t> parse_seed_range(const std::string& flag, const std::string& text);
/// Takes --cycles, --time or --events into `length` (returns false for
/// another flag).
bool parse_run_length_flag(RunLength& length, const std::string& flag, const ArgValue& value);
/// "a,b,c" split at the commas (an empty text gives one empty item).
std::vector<std::string> split_list(const std::string& text);

}  // namespace gran
