// gran_bench: all benchmarks of granserve in one executable. Each area adds
// its own bench/<area>_bench.cpp to the list in tests/CMakeLists.txt.
#include <benchmark/benchmark.h>

#include "core/analysis/control_parameter.h"

namespace {

// A floor for the harness itself: eq. (R) evaluated for the panels4-C preset.
void BM_ControlParameter(benchmark::State& state) {
  gran::SimConfig config;
  config.box.width = 40.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gran::control_parameter_R(config));
  }
}
BENCHMARK(BM_ControlParameter);

}  // namespace

BENCHMARK_MAIN();
