// gransim run: one event-driven run from a preset or a config file, NDJSON
// out (one line per occupation sample, then one summary line).
//
//   gransim run (--preset NAME | --config FILE.json | --load-state FILE)
//       [--set key.path=value ...] [--seed S]
//       (--cycles N | --time SECONDS | --events N)
//       [--sample-every CYCLES | --sample-dt SECONDS] [--out FILE]
//       [--save-state FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/edmd/observables.h"
#include "core/edmd/predict.h"
#include "core/edmd/simulation.h"
#include "server/cli/cli.h"
#include "server/io/config_json.h"
#include "server/io/observables_json.h"

namespace gran {

namespace {

using json = nlohmann::ordered_json;

const char* kRunUsage =
    "usage: gransim run (--preset NAME | --config FILE.json | --load-state FILE)\n"
    "                   [--set key.path=value ...] [--seed S]\n"
    "                   (--cycles N | --time SECONDS | --events N)\n"
    "                   [--sample-every CYCLES | --sample-dt SECONDS]\n"
    "                   [--out FILE] [--save-state FILE]\n"
    "\n"
    "Runs the event-driven simulation and writes NDJSON: one line per sample\n"
    "{\"t\",\"cycle\",\"events\",\"compartments\":[{\"counts\",\"kinetic\"}],\"energy\"}, then\n"
    "one {\"summary\": {...}} line. --set takes dotted preset keys (species.1.mass=0.1309,\n"
    "box.periodic_x=true). --load-state continues a run saved with --save-state (its\n"
    "config and sampling come from the file). Progress goes to stderr.\n";

double parse_number(const std::string& flag, const std::string& text, bool positive) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v) || (positive ? !(v > 0) : v < 0)) {
    throw UsageError{flag + " = " + text + ": allowed " +
                     (positive ? "a finite number > 0" : "a finite number >= 0")};
  }
  return v;
}

std::uint64_t parse_count(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || text[0] == '-') {
    throw UsageError{flag + " = " + text + ": allowed a non-negative integer"};
  }
  return v;
}

json sample_json(const OccupationSample& s) {
  json comps = json::array();
  for (std::size_t c = 0; c < s.counts.size(); ++c) {
    comps.push_back({{"counts", s.counts[c]}, {"kinetic", s.kinetic[c]}});
  }
  return {{"t", s.t},
          {"cycle", s.cycle},
          {"events", s.events},
          {"compartments", comps},
          {"energy", {{"kinetic", s.kinetic_total}, {"potential", s.potential_total}}}};
}

json summary_json(const Simulation& sim, std::uint64_t events, double cycles, double wall) {
  json j;
  j["events"] = events;
  j["cycles"] = cycles;
  j["t"] = sim.time();
  j["cycle"] = sim.cycle();
  j["events_total"] = sim.events();
  j["wall_seconds"] = wall;
  j["events_per_second"] = wall > 0 ? events / wall : 0.0;
  j["drive"] = drive_json(sim.config());
  // The session API's schema (GET /api/sessions/{id}/observables), one codec.
  j["observables"] = observables_json(sim.observables(), sim.config());
  return json{{"summary", j}};
}

}  // namespace

int run_main(const std::vector<std::string>& args) {
  ModelArgs source;
  std::optional<std::string> load_state, save_state, out_file;
  std::optional<std::uint64_t> seed, events_target;
  std::optional<double> cycles_target, time_target, sample_every, sample_dt;
  const auto flag = [&](const std::string& a, const ArgValue& value) {
    if (a == "--load-state") {
      load_state = value();
    } else if (a == "--save-state") {
      save_state = value();
    } else if (a == "--out") {
      out_file = value();
    } else if (a == "--seed") {
      seed = parse_count(a, value());
    } else if (a == "--cycles") {
      cycles_target = parse_number(a, value(), false);
    } else if (a == "--time") {
      time_target = parse_number(a, value(), false);
    } else if (a == "--events") {
      events_target = parse_count(a, value());
    } else if (a == "--sample-every") {
      sample_every = parse_number(a, value(), true);
    } else if (a == "--sample-dt") {
      sample_dt = parse_number(a, value(), true);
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
  const int stops = cycles_target.has_value() + time_target.has_value() + events_target.has_value();
  if (stops != 1) {
    throw UsageError{std::string("give exactly one of --cycles, --time, --events\n") + kRunUsage};
  }
  if (sample_every && sample_dt) {
    throw UsageError{"give at most one of --sample-every, --sample-dt"};
  }

  std::unique_ptr<Simulation> sim;
  if (load_state) {
    if (!source.sets.empty() || seed || sample_every || sample_dt) {
      throw UsageError{"--load-state takes the config and sampling from the state file: "
                       "--set, --seed, --sample-every and --sample-dt are not allowed with it"};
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

  const double nu = sim->config().drive.frequency;
  double t_end = kNever;
  std::uint64_t budget = UINT64_MAX;
  if (cycles_target) {
    if (!(nu > 0.0)) {
      throw UsageError{"--cycles needs drive.frequency > 0; use --time or --events"};
    }
    t_end = sim->time() + *cycles_target / nu;
  } else if (time_target) {
    t_end = sim->time() + *time_target;
  } else {
    budget = *events_target;
  }

  const auto start = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const std::uint64_t events0 = sim->events();
  const double t0 = sim->time();
  const double cycle0 = sim->cycle();
  double next_progress = 2.0;
  const std::uint64_t chunk = 200000;
  for (;;) {
    const std::uint64_t done = sim->events() - events0;
    const std::uint64_t left = budget - done;
    StopReason why;
    try {
      why = sim->advance(t_end, std::min(left, chunk));
    } catch (const StalledError& e) {
      for (const OccupationSample& s : sim->take_samples()) *out << sample_json(s).dump() << '\n';
      out->flush();
      std::fprintf(stderr, "gransim run: error: %s\n", e.what());
      return 1;
    }
    for (const OccupationSample& s : sim->take_samples()) *out << sample_json(s).dump() << '\n';
    if (why == StopReason::kTimeReached) break;
    if (sim->events() - events0 >= budget) break;
    const double w = wall();
    if (w >= next_progress) {
      next_progress = w + 2.0;
      const double frac = t_end != kNever ? (sim->time() - t0) / (t_end - t0)
                                          : double(sim->events() - events0) / double(budget);
      std::fprintf(stderr,
                   "gransim run: t = %.4g s, cycle %.1f, %llu events, %.3g events/s, %.1f%%\n",
                   sim->time(), sim->cycle(),
                   static_cast<unsigned long long>(sim->events() - events0),
                   (sim->events() - events0) / w, 100.0 * frac);
    }
  }
  const double w = wall();
  *out << summary_json(*sim, sim->events() - events0, sim->cycle() - cycle0, w).dump() << '\n';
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
