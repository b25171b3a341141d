// Event-driven engine benchmarks (issue 3): events per second and driving
// cycles per second for panels4-C, events per second for elastic periodic
// disks at area fraction 0.3 (N = 1e3 .. 1e6), memory per disk, and the
// two event queues on the engine's access pattern (the "hold" model).
//
//   build-s/tests/gran_bench --benchmark_filter='Engine|Queue'
//
// Counters: events_per_s counts every processed event (cell crossings
// included, stale queue entries not); collisions_per_s counts the physical
// ones (disk-disk, walls, base, barrier); bytes_per_disk is
// Simulation::memory_bytes() / N.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>

#include "core/edmd/event_queue.h"
#include "core/edmd/predict.h"
#include "core/edmd/simulation.h"
#include "server/io/config_json.h"
#include "server/io/presets.h"
#include "tests/support/periodic_gas.h"

namespace {

using gran::Simulation;

std::uint64_t physical_events(const Simulation& sim) {
  std::uint64_t n = 0;
  for (const auto& [name, count] : sim.observables().events_by_kind) {
    if (name.rfind("cell_", 0) != 0) n += count;
  }
  return n;
}

void run_chunks(benchmark::State& state, Simulation& sim, std::uint64_t chunk) {
  const std::uint64_t e0 = sim.events();
  const std::uint64_t p0 = physical_events(sim);
  const double c0 = sim.cycle();
  for (auto _ : state) sim.advance(gran::kNever, chunk);
  const double events = static_cast<double>(sim.events() - e0);
  state.counters["events_per_s"] = benchmark::Counter(events, benchmark::Counter::kIsRate);
  state.counters["collisions_per_s"] = benchmark::Counter(
      static_cast<double>(physical_events(sim) - p0), benchmark::Counter::kIsRate);
  state.counters["cycles_per_s"] =
      benchmark::Counter(sim.cycle() - c0, benchmark::Counter::kIsRate);
  state.counters["bytes_per_disk"] =
      static_cast<double>(sim.memory_bytes()) / sim.config().total_count();
  // Events per physical collision: the bookkeeping (cell crossings) a
  // collision costs.
  const double physical = static_cast<double>(physical_events(sim) - p0);
  state.counters["events_per_collision"] = physical > 0 ? events / physical : 0.0;
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
}

// panels4-C: samples every cycle, with the time averages exact (averages:0,
// the default), as 16 looks per cycle (1), or off (2).
void BM_EnginePanels4C(benchmark::State& state) {
  const gran::PresetStore store(gran::default_presets_dir());
  gran::SamplingDef sampling;
  sampling.averages = state.range(0) == 1 ? gran::SamplingDef::Averages::kLooks
                                          : gran::SamplingDef::Averages::kExact;
  sampling.averages_per_sample = state.range(0) == 2 ? 0 : 16;
  Simulation sim(gran::sim_config_from_json(store.load("panels4-C")), sampling);
  sim.advance(500 / 47.0);  // past the initial fall
  run_chunks(state, sim, 1000000);
}
BENCHMARK(BM_EnginePanels4C)->Arg(0)->Arg(1)->Arg(2)->ArgName("averages")->Unit(benchmark::kMillisecond);

// Every event-driven preset as a session runs it (a sample per cycle, the
// exact time averages), past 200 cycles of settling: BM_Preset/<name>.
// Registered at start from the preset directory, so a new preset gets its
// case.
void BM_Preset(benchmark::State& state, const std::string& name) {
  const gran::PresetStore store(gran::default_presets_dir());
  const gran::SimConfig config = gran::sim_config_from_json(store.load(name));
  Simulation sim(config, gran::SamplingDef{});
  sim.advance(200.0 / std::max(config.drive.frequency, 1e-9));
  run_chunks(state, sim, 200000);
}

const bool kPresetsRegistered = [] {
  const gran::PresetStore store(gran::default_presets_dir());
  for (const std::string& name : store.names()) {
    if (store.load(name).value("model", "edmd") != "edmd") continue;
    benchmark::RegisterBenchmark(("BM_Preset/" + name).c_str(), BM_Preset, name)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

// Elastic periodic disks, no gravity, no barrier, area fraction 0.3.
void BM_EnginePeriodic(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const gran::SimConfig c = gran::test::periodic_gas({{"a", n, 1.0, 0.5}}, 0.3);
  gran::SamplingDef sampling;
  sampling.dt = 1e9;  // no samples inside the measurement
  sampling.averages_per_sample = 0;
  Simulation sim(c, sampling);
  sim.advance(gran::kNever, 2ull * n);  // a couple of collisions per disk first
  run_chunks(state, sim, 1000000);
}
BENCHMARK(BM_EnginePeriodic)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);

// The queues alone on the hold model: pop the earliest slot, reschedule it
// and one random other slot a random time later (the engine's pattern: the
// owner and the partner are re-predicted after each event).
template <class Queue>
void BM_QueueHold(benchmark::State& state) {
  const std::uint32_t n = static_cast<std::uint32_t>(state.range(0));
  Queue q;
  q.reset(n);
  std::mt19937_64 rng(1);
  std::exponential_distribution<double> gap(1.0);
  for (std::uint32_t s = 0; s < n; ++s) q.update(s, gap(rng));
  for (auto _ : state) {
    const std::uint32_t s = q.top();
    const double now = q.top_time();
    q.update(s, now + gap(rng));
    q.update(static_cast<std::uint32_t>(rng() % n), now + gap(rng));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_TEMPLATE(BM_QueueHold, gran::EventHeap)->Arg(1000)->Arg(100000)->Arg(1000000);
BENCHMARK_TEMPLATE(BM_QueueHold, gran::CalendarQueue)->Arg(1000)->Arg(100000)->Arg(1000000);

}  // namespace
