// gransim run: one event-driven run from a preset or a config file, NDJSON
// out (one line per occupation sample, then one summary line).
//
//   gransim run (--preset NAME | --config FILE.json | --load-state FILE)
//       [--set key.path=value ...] [--seed S]
//       (--cycles N | --time SECONDS | --events N)
//       [--sample-every CYCLES | --sample-dt SECONDS] [--averages exact|looks]
//       [--out FILE] [--save-state FILE]
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/edmd/simulation.h"
#include "server/cli/cli.h"
#include "server/sweep/run_loop.h"
#include "server/io/config_json.h"

namespace gran {

namespace {

const char* kRunUsage =
    "usage: gransim run (--preset NAME | --config FILE.json | --load-state FILE)\n"
    "                   [--set key.path=value ...] [--seed S]\n"
    "                   (--cycles N | --time SECONDS | --events N)\n"
    "                   [--sample-every CYCLES | --sample-dt SECONDS]\n"
    "                   [--averages exact|looks] [--out FILE] [--save-state FILE]\n"
    "                   [--trajectory FILE --every CYCLES]\n"
    "\n"
    "Runs the event-driven simulation and writes NDJSON: one line per sample\n"
    "{\"t\",\"cycle\",\"events\",\"left_light\",..,\"left_light_kinetic\",..,\"kinetic_total\",\n"
    "\"potential_total\"} (the columns of granserve's CSV; c0_, c1_ .. for other than two\n"
    "compartments), then\n"
    "one {\"summary\": {...}} line. --set takes dotted preset keys (species.1.mass=0.1309,\n"
    "box.periodic_x=true). --load-state continues a run saved with --save-state (its\n"
    "config and sampling come from the file). --averages: the summary's time averages\n"
    "(profiles, histograms, temperatures) as exact integrals along every flight (the\n"
    "default), or from 16 looks at the whole box per sample interval, the checked\n"
    "alternative. --trajectory writes frames every CYCLES from the start in extended\n"
    "XYZ (OVITO, ASE, MDAnalysis: positions x and height z as x y, velocities, species,\n"
    "radius, mass; the box and barrier as metadata). Progress goes to stderr.\n";

}  // namespace

int run_main(const std::vector<std::string>& args) {
  ModelArgs source;
  std::optional<std::string> load_state, save_state, out_file, trajectory_file;
  std::optional<double> trajectory_every;
  std::optional<std::uint64_t> seed;
  std::optional<double> sample_every, sample_dt;
  std::optional<SamplingDef::Averages> averages;
  RunLength length;
  const auto flag = [&](const std::string& a, const ArgValue& value) {
    if (a == "--load-state") {
      load_state = value();
    } else if (a == "--save-state") {
      save_state = value();
    } else if (a == "--out") {
      out_file = value();
    } else if (a == "--trajectory") {
      trajectory_file = value();
    } else if (a == "--every") {
      trajectory_every = parse_number(a, value(), true);
    } else if (a == "--seed") {
      seed = parse_count(a, value());
    } else if (parse_run_length_flag(length, a, value)) {
    } else if (a == "--sample-every") {
      sample_every = parse_number(a, value(), true);
    } else if (a == "--sample-dt") {
      sample_dt = parse_number(a, value(), true);
    } else if (a == "--averages") {
      const std::string v = value();
      if (v == "exact") {
        averages = SamplingDef::Averages::kExact;
      } else if (v == "looks") {
        averages = SamplingDef::Averages::kLooks;
      } else {
        throw UsageError{"--averages = " + v + ": allowed exact, looks"};
      }
    } else {
      return false;
    }
    return true;
  };
  if (!parse_command_args(args, kRunUsage, source, flag)) return 0;
  const int sources = source.sources() + load_state.has_value();
  if (sources != 1) {
    throw UsageError{std::string("give exactly one of --preset, --config, --load-state\n") +
                     kRunUsage};
  }
  length.require_one(kRunUsage);
  if (sample_every && sample_dt) {
    throw UsageError{"give at most one of --sample-every, --sample-dt"};
  }

  std::unique_ptr<Simulation> sim;
  if (load_state) {
    if (!source.sets.empty() || seed || sample_every || sample_dt || averages) {
      throw UsageError{"--load-state takes the config and sampling from the state file: "
                       "--set, --seed, --sample-every, --sample-dt and --averages are not "
                       "allowed with it"};
    }
    std::ifstream in(*load_state);
    if (!in) throw UsageError{"--load-state " + *load_state + ": cannot open the file"};
    sim = std::make_unique<Simulation>(Simulation::load(in));
  } else {
    nlohmann::json doc = load_model_document(source, "edmd");
    if (seed) doc["seed"] = *seed;
    const SimConfig config = sim_config_from_json(doc);
    SamplingDef sampling;
    if (sample_every) sampling.every_cycles = *sample_every;
    if (sample_dt) sampling.dt = *sample_dt;
    if (averages) sampling.averages = *averages;
    try {
      sim = std::make_unique<Simulation>(config, sampling);
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "gransim run: error: %s\n", e.what());
      return 1;
    }
  }

  std::ofstream file;
  std::ostream* out = &std::cout;
  if (out_file) {
    file.open(*out_file);
    if (!file) throw UsageError{"--out " + *out_file + ": cannot open the file for writing"};
    out = &file;
  }

  if (trajectory_file.has_value() != trajectory_every.has_value()) {
    throw UsageError{"give --trajectory FILE and --every CYCLES together"};
  }
  std::ofstream trajectory;
  if (trajectory_file) {
    trajectory.open(*trajectory_file);
    if (!trajectory) {
      throw UsageError{"--trajectory " + *trajectory_file + ": cannot open the file for writing"};
    }
  }

  RunOutput output;
  output.ndjson = out;
  if (trajectory_file) {
    output.trajectory = &trajectory;
    output.trajectory_every = *trajectory_every;
  }
  output.progress_prefix = "gransim run";
  const RunEnd end = run_simulation(*sim, length, output);
  if (!end.error.empty()) {
    std::fprintf(stderr, "gransim run: error: %s\n", end.error.c_str());
    return 1;
  }
  *out << end.summary.dump() << '\n';
  out->flush();
  if (save_state) {
    std::ofstream st(*save_state);
    if (!st) throw UsageError{"--save-state " + *save_state + ": cannot open the file"};
    sim->save(st);
    if (!st) {
      std::fprintf(stderr, "gransim run: error: writing %s failed\n", save_state->c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace gran
