// gransim: batch runs of the engine and the mean-field model.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "server/cli/cli.h"
#include "server/io/json_reader.h"

namespace gran {
// Subcommands are declared here and defined in server/cli_<name>.cpp.
int run_main(const std::vector<std::string>& args);
int analyze_main(const std::vector<std::string>& args);  // server/cli/cli_analyze.cpp
int meanfield_main(const std::vector<std::string>& args);  // server/cli/cli_meanfield.cpp
int phase_main(const std::vector<std::string>& args);      // server/cli/cli_phase.cpp
int reproduce_main(const std::vector<std::string>& args);  // server/cli/cli_reproduce.cpp
int sweep_main(const std::vector<std::string>& args);      // server/cli/cli_sweep.cpp
}  // namespace gran

namespace {

// Registered subcommands; each issue adds its own.
const gran::Command kCommands[] = {
    {"help", "print this help", nullptr},
    {"run", "event-driven simulation run, NDJSON samples + summary", gran::run_main},
    {"analyze", "residence times, spectrum, regime, velocity fit of a series", gran::analyze_main},
    {"meanfield", "mean-field run (CVODE), NDJSON states + regime summary", gran::meanfield_main},
    {"phase", "mean-field phase diagram (phase1, phase2) as JSON", gran::phase_main},
    {"reproduce", "the paper's figures: data (CSV, JSON, PNG) + report.md", gran::reproduce_main},
    {"sweep", "event-driven runs over parameter axes and seeds (threads, MPI)", gran::sweep_main},
};

void print_usage(FILE* out) {
  std::fprintf(out, "usage: gransim COMMAND [ARGS...]\n\ncommands:\n");
  for (const gran::Command& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out, "\nRun 'gransim COMMAND --help' for a command's flags.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help")) {
    print_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const gran::Command& c : kCommands) {
    if (std::strcmp(c.name, argv[1]) != 0 || !c.main) continue;
    try {
      return c.main(args);
    } catch (const gran::UsageError& e) {
      std::fprintf(stderr, "gransim %s: %s\n", c.name, e.message.c_str());
      return 2;
    } catch (const gran::FieldError& e) {
      std::fprintf(stderr, "gransim %s: error: %s\n", c.name, e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gransim %s: error: %s\n", c.name, e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "gransim: unknown command '%s'\n\n", argv[1]);
  print_usage(stderr);
  return 2;
}
