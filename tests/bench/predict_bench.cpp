// Cost of one call of each predictor (core/edmd/predict.h, core/edmd/drive.h) on
// states typical of the paper's setup (sigma = 0.5 cm, g = 981, A = 0.2 cm,
// nu = 47 Hz, speeds ~1e2 cm/s). Reports only.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/edmd/drive.h"
#include "core/edmd/pair_scan.h"
#include "core/edmd/predict.h"
#include "core/edmd/system.h"

namespace {

using gran::kNever;

struct State4 {
  double x, z, vx, vz;
};

std::vector<State4> states(double x0, double x1, double z0, double z1, double v, int n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<State4> s(n);
  for (State4& q : s) {
    q = {x0 + (x1 - x0) * u(rng), z0 + (z1 - z0) * u(rng), v * (2.0 * u(rng) - 1.0),
         v * (2.0 * u(rng) - 1.0)};
  }
  return s;
}

void BM_DiskDisk(benchmark::State& state) {
  const auto s = states(-1.0, 1.0, -1.0, 1.0, 50.0, 4096);
  std::size_t i = 0;
  for (auto _ : state) {
    const State4& q = s[i++ & 4095];
    benchmark::DoNotOptimize(gran::disk_disk(q.x, q.z, q.vx, q.vz, 0.5));
  }
}
BENCHMARK(BM_DiskDisk);

void BM_LevelZ(benchmark::State& state) {
  const auto s = states(-1.0, 1.0, 0.0, 2.0, 100.0, 4096);
  std::size_t i = 0;
  for (auto _ : state) {
    const State4& q = s[i++ & 4095];
    benchmark::DoNotOptimize(gran::level_z(q.z, q.vz, 981.0, 1.0, q.vx > 0.0 ? 1 : -1));
  }
}
BENCHMARK(BM_LevelZ);

// Disks within 1 cm of a barrier's top end (h = 6 cm), no horizon: most are
// rejected by the cheap window test, about 5 % run the quartic ladder.
void BM_DiskPointNearEnd(benchmark::State& state) {
  const auto s = states(9.0, 11.0, 0.3, 8.3, 80.0, 4096);
  std::size_t i = 0;
  for (auto _ : state) {
    const State4& q = s[i++ & 4095];
    benchmark::DoNotOptimize(gran::disk_point(q.x, q.z, q.vx, q.vz, 981.0, 10.0, 6.0, 0.25));
  }
}
BENCHMARK(BM_DiskPointNearEnd);

// The same disks against the whole barrier (faces + end), horizon 10 ms.
void BM_DiskBarrier(benchmark::State& state) {
  const auto s = states(9.0, 11.0, 0.3, 8.3, 80.0, 4096);
  const gran::BarrierGeom b{10.0, 6.0, state.range(0) * 0.1};
  std::size_t i = 0;
  for (auto _ : state) {
    const State4& q = s[i++ & 4095];
    benchmark::DoNotOptimize(gran::disk_barrier(q.x, q.z, q.vx, q.vz, 981.0, 0.25, b, 0.01));
  }
}
BENCHMARK(BM_DiskBarrier)->Arg(0)->Arg(5);  // thickness 0 and 0.5 cm

// Disks in the bottom row (bottom 0 .. 0.6 cm above the base's top), horizon 50 ms.
void BM_BaseContact(benchmark::State& state) {
  const auto s = states(0.0, 0.0, 0.45, 1.05, 100.0, 4096);
  gran::BaseMotion base;
  base.waveform = static_cast<gran::Waveform>(state.range(0));
  base.amplitude = 0.2;
  base.frequency = 47.0;
  state.SetLabel(gran::to_string(base.waveform));
  std::size_t i = 0;
  double t = 3.0;
  for (auto _ : state) {
    const State4& q = s[i++ & 4095];
    t += 1e-7;
    benchmark::DoNotOptimize(gran::next_base_contact(q.z, q.vz, 981.0, t, base, 0.25, t + 0.05));
  }
}
BENCHMARK(BM_BaseContact)
    ->Arg(static_cast<int>(gran::Waveform::kTriangle))
    ->Arg(static_cast<int>(gran::Waveform::kSawtooth))
    ->Arg(static_cast<int>(gran::Waveform::kSine))
    ->Arg(static_cast<int>(gran::Waveform::kNone));

// One prediction's pair tests against n other disks (the paper's 90 with
// no grid; 8 and 32 for comparison): the loop of state_at() and disk_disk()
// over the 48-byte records that the cell lists run, and the SIMD kernel of
// pair_scan.h over the structure-of-arrays copy. Per prediction; divide by
// n for a pair. Disks at local times up to 0.05 s back, under gravity.
struct Disks {
  gran::System sys;
  std::vector<double> x, z, vx, vz, t, r;
};
Disks disks(int n) {
  Disks d;
  d.sys.g = 981.0;
  d.sys.species_props = {{1.0, 0.25}};
  d.sys.resize(static_cast<std::uint32_t>(n));
  const auto s = states(0.0, 10.0, 0.0, 10.0, 50.0, n);
  for (int j = 0; j < n; ++j) {
    d.sys.kin[j] = {s[j].x, s[j].z, s[j].vx, s[j].vz, 1.0 - 0.05 * j / n, 0, 0};
    d.x.push_back(s[j].x);
    d.z.push_back(s[j].z);
    d.vx.push_back(s[j].vx);
    d.vz.push_back(s[j].vz);
    d.t.push_back(1.0 - 0.05 * j / n);
    d.r.push_back(0.25);
  }
  for (auto* v : {&d.x, &d.z, &d.vx, &d.vz, &d.t, &d.r}) v->resize(gran::padded_size(n), 0.0);
  return d;
}

void BM_PairLoop(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Disks d = disks(n);
  std::uint32_t self = 0;
  for (auto _ : state) {
    self = (self + 1) % static_cast<std::uint32_t>(n);
    const gran::Kinematics k = d.sys.state_at(self, 1.0);
    double best = kNever;
    std::uint32_t at = 0;
    for (std::uint32_t j = 0; j < static_cast<std::uint32_t>(n); ++j) {
      if (j == self) continue;
      const gran::Kinematics o = d.sys.state_at(j, 1.0);
      const double te = 1.0 + gran::disk_disk(o.x - k.x, o.z - k.z, o.vx - k.vx, o.vz - k.vz, 0.5);
      if (te < best) {
        best = te;
        at = j;
      }
    }
    benchmark::DoNotOptimize(best);
    benchmark::DoNotOptimize(at);
  }
}
BENCHMARK(BM_PairLoop)->Arg(8)->Arg(32)->Arg(90);

void BM_PairKernel(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Disks d = disks(n);
  state.SetLabel(gran::pair_scan_target());
  const gran::TrajectoryArrays all{d.x.data(),
                                   d.z.data(),
                                   d.vx.data(),
                                   d.vz.data(),
                                   d.t.data(),
                                   d.r.data(),
                                   static_cast<std::size_t>(n)};
  std::uint32_t self = 0;
  for (auto _ : state) {
    self = (self + 1) % static_cast<std::uint32_t>(n);
    const gran::Kinematics k = d.sys.state_at(self, 1.0);
    benchmark::DoNotOptimize(
        gran::earliest_contact_all(all, {k.x, k.z, k.vx, k.vz, 0.25, self}, 1.0, 981.0));
  }
}
BENCHMARK(BM_PairKernel)->Arg(8)->Arg(32)->Arg(90);

}  // namespace
