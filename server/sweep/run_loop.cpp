// gransim run's loop: see server/sweep/run_loop.h.
#include "server/sweep/run_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/edmd/simulation.h"
#include "core/util/never.h"
#include "core/util/task.h"
#include "server/io/columns.h"
#include "server/io/config_json.h"
#include "server/io/extxyz.h"
#include "server/io/observables_json.h"

namespace gran {

namespace {

using json = nlohmann::ordered_json;

json summary_json(const Simulation& sim, std::uint64_t events, double cycles, double wall,
                  bool with_wall) {
  json j;
  j["events"] = events;
  j["cycles"] = cycles;
  j["t"] = sim.time();
  j["cycle"] = sim.cycle();
  j["events_total"] = sim.events();
  if (with_wall) {
    j["wall_seconds"] = wall;
    j["events_per_second"] = wall > 0 ? events / wall : 0.0;
  }
  j["drive"] = drive_json(sim.config());
  // The session API's schema (GET /api/sessions/{id}/observables), one codec.
  j["observables"] = observables_json(sim.observables(), sim.config());
  return json{{"summary", j}};
}

}  // namespace

void RunLength::require_one(const std::string& usage) const {
  if (cycles.has_value() + seconds.has_value() + events.has_value() != 1)
    throw UsageError{"give exactly one of --cycles, --time, --events\n" + usage};
}

void RunLength::check_drive(double frequency) const {
  if (cycles && !(frequency > 0.0))
    throw UsageError{"--cycles needs drive.frequency > 0; use --time or --events"};
}

json sample_json(const OccupationSample& s, const std::vector<std::string>& species) {
  json j = {{"t", s.t}};
  // A whole cycle is written as an integer (1, not 1.0), as in the CSV.
  if (s.cycle == std::floor(s.cycle) && std::fabs(s.cycle) < 9e15) {
    j["cycle"] = static_cast<std::int64_t>(s.cycle);
  } else {
    j["cycle"] = s.cycle;
  }
  j["events"] = s.events;
  // The one column schema (server/io/columns.h): the counts, then the
  // kinetic energies, by compartment and species name.
  const int K = static_cast<int>(s.counts.size());
  for (int a = 0; a < K; ++a) {
    for (std::size_t m = 0; m < species.size(); ++m) {
      j[count_column(a, K, species[m])] = s.counts[static_cast<std::size_t>(a)][m];
    }
  }
  for (int a = 0; a < K; ++a) {
    for (std::size_t m = 0; m < species.size(); ++m) {
      j[count_column(a, K, species[m], "_kinetic")] = s.kinetic[static_cast<std::size_t>(a)][m];
    }
  }
  j["kinetic_total"] = s.kinetic_total;
  j["potential_total"] = s.potential_total;
  return j;
}

RunEnd run_simulation(Simulation& sim, const RunLength& length, const RunOutput& output) {
  const double nu = sim.config().drive.frequency;
  length.check_drive(nu);
  double t_end = kNever;
  std::uint64_t budget = UINT64_MAX;
  if (length.cycles) {
    t_end = sim.time() + *length.cycles / nu;
  } else if (length.seconds) {
    t_end = sim.time() + *length.seconds;
  } else {
    budget = length.events.value_or(0);
  }

  const auto start = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<std::string> species;
  for (const SpeciesDef& sp : sim.config().species) species.push_back(sp.name);
  auto emit = [&] {
    for (const OccupationSample& s : sim.take_samples()) {
      if (output.ndjson) *output.ndjson << sample_json(s, species).dump() << '\n';
      if (output.on_sample) output.on_sample(s);
    }
  };
  RunEnd end;
  const std::uint64_t events0 = sim.events();
  const double t0 = sim.time();
  const double cycle0 = sim.cycle();
  double next_progress = 2.0;
  const std::uint64_t chunk = 200000;
  // Trajectory frames at cycle0 + k * every, the first at the start: each
  // advance stops at the next frame's time (a run split at any times gives
  // the same bits: Simulation.ChunkedAdvanceGivesTheSameBits).
  const bool frames = output.trajectory != nullptr;
  if (frames) {
    if (!(output.trajectory_every > 0.0) || !(nu > 0.0))
      throw UsageError{"--trajectory needs --every CYCLES > 0 and drive.frequency > 0"};
  }
  std::uint64_t frame = 0;
  const auto frame_time = [&](std::uint64_t k) {
    return (cycle0 + static_cast<double>(k) * output.trajectory_every) / nu;
  };
  const auto write_frame = [&] {
    std::string text;
    append_extxyz_frame(text, sim.snapshot());
    *output.trajectory << text;
    ++frame;
  };
  if (frames) write_frame();
  for (;;) {
    const std::uint64_t done = sim.events() - events0;
    const std::uint64_t left = budget - done;
    const double stop_at = frames ? std::min(t_end, frame_time(frame)) : t_end;
    StopReason why;
    try {
      why = sim.advance(stop_at, std::min(left, chunk));
      if (frames && why == StopReason::kTimeReached && stop_at < t_end) {
        write_frame();
        continue;  // not the run's end: on to the next frame
      }
    } catch (const StalledError& e) {
      emit();
      if (output.ndjson) output.ndjson->flush();
      end.error = e.what();
      end.wall_seconds = wall();
      return end;
    }
    emit();
    if (why == StopReason::kTimeReached) break;
    if (sim.events() - events0 >= budget) break;
    // A server sweep's DELETE stops the run here (no TaskScope: no-op).
    task_checkpoint(t_end != kNever ? (sim.time() - t0) / (t_end - t0)
                                    : double(sim.events() - events0) / double(budget));
    const double w = wall();
    if (!output.progress_prefix.empty() && w >= next_progress) {
      next_progress = w + 2.0;
      const double frac = t_end != kNever ? (sim.time() - t0) / (t_end - t0)
                                          : double(sim.events() - events0) / double(budget);
      std::fprintf(stderr, "%s: t = %.4g s, cycle %.1f, %llu events, %.3g events/s, %.1f%%\n",
                   output.progress_prefix.c_str(), sim.time(), sim.cycle(),
                   static_cast<unsigned long long>(sim.events() - events0),
                   (sim.events() - events0) / w, 100.0 * frac);
    }
  }
  // The last frame at the run's end when it falls on the grid.
  if (frames && t_end != kNever && std::fabs(frame_time(frame) - t_end) <= 1e-9 * (1.0 + t_end))
    write_frame();
  end.wall_seconds = wall();
  end.summary = summary_json(sim, sim.events() - events0, sim.cycle() - cycle0, end.wall_seconds,
                             output.wall_in_summary);
  return end;
}

}  // namespace gran
