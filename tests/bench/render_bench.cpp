// Snapshot rendering: OSMesa draw + libpng encode of a panels4-C picture.
//
// The scene is built by hand from the preset's geometry (box 40 x 41.2 cm,
// one barrier 6 cm high at x = 20, 60 light and 30 heavy disks of 0.5 cm),
// in a clustered state: most grains packed near the base on the left, a
// dilute gas on the right. Placement is deterministic (fixed seed) and free of
// overlaps, so the figure does not depend on the engine.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>

#include "core/edmd/snapshot.h"
#include "server/render/renderer.h"

namespace {

gran::Snapshot panels4c_snapshot() {
  gran::Snapshot s;
  s.t = 12.3;
  s.box_width = 40.0;
  s.box_height = 41.2;
  s.base_z = 0.12;
  s.barriers.push_back({20.0, 6.0, 0.0});
  s.species_names = {"light", "heavy"};
  std::mt19937 rng(1);
  const double radius = 0.25;
  auto place = [&](std::uint16_t species, double x_lo, double x_hi, double z_hi) {
    std::uniform_real_distribution<double> ux(x_lo + radius, x_hi - radius);
    std::uniform_real_distribution<double> uz(s.base_z + radius, z_hi);
    for (;;) {
      const double x = ux(rng), z = uz(rng);
      bool free = true;
      for (const gran::DiskView& d : s.disks) {
        free = free && std::hypot(d.x - x, d.z - z) >= 2.0 * radius;
      }
      if (free) {
        s.disks.push_back({x, z, radius, species});
        return;
      }
    }
  };
  // Left: 50 light, 27 heavy in a dense layer; right: the rest as a gas.
  for (int k = 0; k < 27; ++k) place(1, 0.0, 20.0, 2.5);
  for (int k = 0; k < 50; ++k) place(0, 0.0, 20.0, 4.0);
  for (int k = 0; k < 3; ++k) place(1, 20.0, 40.0, 3.0);
  for (int k = 0; k < 10; ++k) place(0, 20.0, 40.0, 12.0);
  return s;
}

void BM_RenderSnapshotPng(benchmark::State& state) {
  const gran::Snapshot s = panels4c_snapshot();
  const int width = static_cast<int>(state.range(0));
  const int height = static_cast<int>(state.range(1));
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string png = gran::render_snapshot_png(s, width, height);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_bytes"] = static_cast<double>(bytes);
  state.SetLabel("panels4-C, 90 disks");
}
BENCHMARK(BM_RenderSnapshotPng)
    ->Args({800, 600})
    ->Args({320, 240})
    ->Args({1920, 1080})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
