#include "core/analysis/recorded_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/util/format.h"
#include "core/edmd/simulation.h"

namespace gran {

RecordedRun record_run(const SimConfig& config, const RecordOptions& opt) {
  if (!(opt.cycles > 0.0) || !std::isfinite(opt.cycles)) {
    throw std::invalid_argument("record_run: cycles = " + shortest(opt.cycles) + ", needs > 0");
  }
  if (!(opt.window_cycles > 0.0)) {
    throw std::invalid_argument("record_run: window_cycles = " + shortest(opt.window_cycles) +
                                ", needs > 0");
  }
  if (!(config.drive.frequency > 0.0)) {
    throw std::invalid_argument("record_run: the run is measured in cycles; drive.frequency > 0");
  }
  const auto start = std::chrono::steady_clock::now();
  RecordedRun r;
  r.config = config;
  Simulation sim(config);
  const double nu = config.drive.frequency;
  if (opt.profile_blocks < 1) {
    throw std::invalid_argument("record_run: profile_blocks = " +
                                std::to_string(opt.profile_blocks) + ", needs >= 1");
  }
  const bool split = opt.full_empty && config.compartments == 2 && config.species.size() == 2;
  const bool box = opt.box_profiles && config.compartments == 1;
  // The profiles' time blocks: equal parts of the recorded stretch.
  const double block_cycles =
      std::max(opt.window_cycles, (opt.cycles - opt.discard_cycles) / opt.profile_blocks);
  auto block_of = [&](double c) {
    const double k = std::floor((c - opt.discard_cycles) / block_cycles);
    return static_cast<std::size_t>(std::clamp(k, 0.0, opt.profile_blocks - 1.0));
  };
  std::vector<OccupationSample> all;
  all.reserve(static_cast<std::size_t>(opt.cycles) + 1);
  for (double c = 0.0; c < opt.cycles;) {
    const double c_next = std::min(opt.cycles, c + opt.window_cycles);
    std::uint64_t budget = UINT64_MAX;
    if (opt.max_events_per_cycle > 0.0) {
      const double allowed = opt.max_events_per_cycle * c_next;
      budget = allowed > static_cast<double>(sim.events())
                   ? static_cast<std::uint64_t>(allowed) - sim.events()
                   : 0;
    }
    try {
      if (sim.advance(c_next / nu, budget) == StopReason::kEventBudget) {
        r.error = "more than " + shortest(opt.max_events_per_cycle) +
                  " events per cycle on average by cycle " + shortest(std::floor(sim.cycle())) +
                  " (a bed near inelastic collapse); stopped";
      }
    } catch (const StalledError& e) {
      r.error = "stalled at cycle " + shortest(std::floor(sim.cycle())) + ": " + e.what();
    }
    std::vector<OccupationSample> window = sim.take_samples();
    if ((split || box) && r.error.empty()) {
      const WindowTally tally = sim.take_window();
      if (c >= opt.discard_cycles) {
        if (split) r.full_empty.add_window(tally, block_of(c));
        if (box) r.box_profiles.add(tally, 0, block_of(c));
      }
    }
    all.insert(all.end(), std::make_move_iterator(window.begin()),
               std::make_move_iterator(window.end()));
    if (opt.on_window) opt.on_window(sim);
    if (!r.error.empty()) break;
    c = c_next;
  }
  r.series = series_from_samples(all);
  r.observables = sim.observables();
  r.snapshot = sim.snapshot();
  r.cycles = sim.cycle();
  r.events = sim.events();
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace gran
