// Mean-field benchmarks: one mft_solut-B run to t = 4000 tau_s (target < 20
// ms), the regime classification of that run, and phase1 diagrams (target:
// 64 x 64 in < 30 s on 2 cores). Report only.
//
//   build-mf/tests/gran_bench --benchmark_filter='MeanField|Phase1'
#include <benchmark/benchmark.h>

#include "core/meanfield/mean_field.h"
#include "core/meanfield/mean_field_analysis.h"
#include "core/meanfield/phase_diagram.h"

namespace {

gran::MeanFieldParams mft_solut_B() {
  gran::MeanFieldParams p;  // the preset's values: N1 70, N2 20, m2/m1 8, r 0.85
  p.R_MF = 12.0;
  return p;
}

// Plain integration to 4000 tau_s with the state written every tau_s (the CLI's
// output cadence), CVODE BDF + dense Newton with the exact Jacobian.
void BM_MeanFieldMftSolutB_Integrate4000(benchmark::State& state) {
  const gran::MeanFieldModel m(mft_solut_B());
  std::vector<double> times;
  for (double t = 0.0; t <= 4000.0; t += 1.0) times.push_back(t);
  for (auto _ : state) {
    auto states = gran::integrate(m, m.initial_state(), times);
    benchmark::DoNotOptimize(states.back().data());
  }
}
BENCHMARK(BM_MeanFieldMftSolutB_Integrate4000)->Unit(benchmark::kMillisecond);

// What `gransim meanfield --preset mft_solut-B` does minus JSON: the full run to
// 4000 tau_s with an observer each tau_s, extremum tracking and the regime.
void BM_MeanFieldMftSolutB_ClassifiedRun4000(benchmark::State& state) {
  const gran::MeanFieldModel m(mft_solut_B());
  gran::RegimeOptions o;
  o.t_max = 4000.0;
  o.output_interval = 1.0;
  double sink = 0.0;
  for (auto _ : state) {
    auto r = gran::classify_run(m, o, [&](double, const double* y) { sink += y[0]; });
    benchmark::DoNotOptimize(r.period);
  }
  benchmark::DoNotOptimize(sink);
}
BENCHMARK(BM_MeanFieldMftSolutB_ClassifiedRun4000)->Unit(benchmark::kMillisecond);

// A phase-diagram point as the sweep runs it (early stop once classified).
void BM_MeanFieldClassifyPointEarlyStop(benchmark::State& state) {
  const gran::MeanFieldModel m(mft_solut_B());
  gran::RegimeOptions o;
  o.t_max = 20000.0;
  for (auto _ : state) {
    auto r = gran::classify_run(m, o);
    benchmark::DoNotOptimize(r.period);
  }
}
BENCHMARK(BM_MeanFieldClassifyPointEarlyStop)->Unit(benchmark::kMillisecond);

// phase1 at N x N with bisected transitions, all cores.
void BM_Phase1Diagram(benchmark::State& state) {
  gran::PhaseSweep s;  // phase1 preset: m2/m1 in [1, 10], R_MF in [0.5, 80]
  s.nx = s.ny = static_cast<int>(state.range(0));
  int runs = 0;
  for (auto _ : state) {
    const auto d = gran::compute_phase_diagram(s);
    runs = d.runs;
    state.counters["threads"] = d.threads;
  }
  state.counters["runs"] = runs;
}
BENCHMARK(BM_Phase1Diagram)->Arg(16)->Arg(64)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
