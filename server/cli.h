// gransim: the batch command line. Each subcommand lives in its own
// server/cli_<name>.cpp and is listed in kCommands (gransim_main.cpp).
#pragma once

#include <string>
#include <vector>

namespace gran {

/// A subcommand's entry point: args exclude "gransim" and the command name.
/// Returns the process exit code (0 ok, 1 run failure, 2 usage error).
using CommandMain = int (*)(const std::vector<std::string>& args);

struct Command {
  const char* name;
  const char* summary;
  CommandMain main;
};

/// Thrown for bad command-line use; main prints it with the usage, exit 2.
struct UsageError {
  std::string message;
};

}  // namespace gran
