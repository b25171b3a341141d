// The profiles of figprofili as the reproduction builds them
// (core/analysis/profile_record.h): window sums added as they are, dropped
// bins, and errors over time blocks.
#include "core/analysis/profile_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/analysis/full_empty.h"

namespace gran {
namespace {

// A window of one compartment, one species, three bins of 0.5 cm in a 2 cm
// wide compartment: occupancy, kinetic energy and passages per bin.
WindowTally window(double looks, std::vector<double> occ, std::vector<double> ke,
                   std::vector<double> pass) {
  WindowTally w;
  w.looks = looks;
  w.z_lo = 0.0;
  w.z_bin = 0.5;
  w.compartment_width = 2.0;
  w.occupancy = {{occ}};
  w.kinetic = {{ke}};
  w.passages = {{pass}};
  return w;
}

// A long run, seen by the old way and by the record. The old way took each
// window as the difference of the running averages times their look counts
// (density = n / (looks area), then n = density * looks), so a bin the window
// never reached got a residue of round-off instead of 0, and a temperature
// from residues (densities of +-1e-22 and temperatures of -2048 erg in the
// sparse bins of a 3e5-cycle run). The record adds each kept window's sums as
// they are: to round-off where the windows reached a bin, exactly 0 where
// none did. Bin 2 is reached only by windows that are not kept (the first,
// and every seventh odd one).
TEST(ProfileRecord, AddsWindowsDirectlyWhereDifferencesOfAveragesLeaveResidues) {
  std::vector<WindowTally> windows = {
      window(4.8e6, {5.1e7, 3.3e6, 1234.5}, {2.3e10, 2.9e9, 4.4e5}, {1e6, 1e5, 90})};
  for (int k = 1; k <= 400; ++k) {
    const bool odd_seventh = k % 2 == 1 && k % 7 == 0;
    windows.push_back(window(320.0, {3400.0 + k, 3.0 + 0.01 * k, odd_seventh ? 2.5 : 0.0},
                             {1.5e6 + k, 1400.0 + k, odd_seventh ? 800.0 : 0.0},
                             {60, 9, odd_seventh ? 1.0 : 0.0}));
  }
  const double area = 0.5 * 17.0;  // a 0.5 cm bin of a 17 cm compartment
  for (WindowTally& w : windows) w.compartment_width = 17.0;
  ProfileRecord direct;
  double ref_n[3] = {}, ref_ke[3] = {}, ref_looks = 0.0;
  double cum_n[3] = {}, cum_ke[3] = {}, cum_looks = 0.0;  // the engine's running sums
  double old_n[3] = {}, old_ke[3] = {};
  for (std::size_t k = 0; k < windows.size(); ++k) {
    const WindowTally& w = windows[k];
    // The running averages before and after the window, as Observables held them.
    double dens_before[3], t_before[3];
    for (int b = 0; b < 3; ++b) {
      dens_before[b] = cum_looks > 0 ? cum_n[b] / (cum_looks * area) : 0.0;
      t_before[b] = cum_n[b] > 0 ? cum_ke[b] / cum_n[b] : 0.0;
    }
    const double looks_before = cum_looks;
    cum_looks += w.looks;
    for (int b = 0; b < 3; ++b) cum_n[b] += w.occupancy[0][0][b], cum_ke[b] += w.kinetic[0][0][b];
    if (k == 0 || k % 2 == 1) continue;  // not kept (an empty compartment's window)
    direct.add(w, 0, 0);
    ref_looks += w.looks;
    for (int b = 0; b < 3; ++b) {
      ref_n[b] += w.occupancy[0][0][b];
      ref_ke[b] += w.kinetic[0][0][b];
      const double dens_after = cum_n[b] / (cum_looks * area);
      const double t_after = cum_n[b] > 0 ? cum_ke[b] / cum_n[b] : 0.0;
      const double n_after = dens_after * cum_looks, n_before = dens_before[b] * looks_before;
      old_n[b] += n_after - n_before;
      old_ke[b] += t_after * n_after - t_before[b] * n_before;
    }
  }
  const ProfileEstimate e = direct.estimate(0.0);
  for (int b = 0; b < 2; ++b) {
    // Sums of 200 numbers: round-off, 1e-14 relative.
    EXPECT_NEAR(e.mean.density[0][b], ref_n[b] / (ref_looks * area), 1e-14 * ref_n[b] / (ref_looks * area));
    EXPECT_NEAR(e.mean.temperature[0][b], ref_ke[b] / ref_n[b], 1e-14 * ref_ke[b] / ref_n[b]);
  }
  // Bin 2: no kept window reached it. The record holds exactly nothing
  // (the bin is empty, not a profile value); the old way a residue.
  EXPECT_EQ(ref_n[2], 0.0);
  double n2 = 0.0, ke2 = 0.0;
  for (const ProfileBlock& p : direct.blocks) n2 += p.occupancy[0][2], ke2 += p.kinetic[0][2];
  EXPECT_EQ(n2, 0.0);
  EXPECT_EQ(ke2, 0.0);
  EXPECT_TRUE(std::isnan(e.mean.temperature[0][2]));
  EXPECT_NE(old_n[2], 0.0);
  EXPECT_NE(old_ke[2], 0.0);
}

// A species' bin with fewer passages than the minimum is dropped (NaN) from
// the estimate; with enough it is kept.
TEST(ProfileRecord, DropsSparseBins) {
  ProfileRecord r;
  for (int k = 0; k < 10; ++k) r.add(window(100.0, {50.0, 5.0, 1.0}, {5e3, 700.0, 90.0}, {30, 6, 4}), 0, k);
  const ProfileEstimate e = r.estimate(kMinProfilePassages);
  EXPECT_TRUE(std::isfinite(e.mean.density[0][0]));     // 300 passages
  EXPECT_TRUE(std::isfinite(e.mean.temperature[0][1]));  // 60
  EXPECT_TRUE(std::isnan(e.mean.density[0][2]));         // 40 < 50
  EXPECT_TRUE(std::isnan(e.mean.temperature[0][2]));
  EXPECT_EQ(e.dropped, 1);
  EXPECT_DOUBLE_EQ(e.passages[0][2], 40.0);
}

// The errors are batch means over the time blocks: blocks with the densities
// 1, 2, 3, 4 (equal looks) have the mean 2.5 and the standard error
// sqrt(4/3 * sum (x - 2.5)^2 / 4^2) = sqrt(4/3 * 5 / 16) = 0.6455.
TEST(ProfileRecord, ErrorsAreBatchMeansOverTimeBlocks) {
  ProfileRecord r;
  for (int k = 0; k < 4; ++k) {
    const double n = (k + 1) * 100.0;  // density n / (100 looks * 1 cm^2) = k + 1
    r.add(window(100.0, {n, 0, 0}, {n * 10.0 * (k + 1), 0, 0}, {100, 0, 0}), 0, k);
  }
  const ProfileEstimate e = r.estimate(0.0);
  EXPECT_EQ(e.blocks, 4);
  EXPECT_DOUBLE_EQ(e.mean.density[0][0], 2.5);
  EXPECT_NEAR(e.density_error[0][0], std::sqrt(4.0 / 3.0 * 5.0 / 16.0), 1e-12);
  // Temperatures 10, 20, 30, 40 weighted by occupancy 100, 200, 300, 400:
  // mean 30; se^2 = 4/3 sum w^2 (T - 30)^2 / (sum w)^2
  //              = 4/3 (1e4 * 400 + 4e4 * 100 + 0 + 1.6e5 * 100) / 1e6 = 32.
  EXPECT_NEAR(e.mean.temperature[0][0], 30.0, 1e-12);
  EXPECT_NEAR(e.temperature_error[0][0], std::sqrt(32.0), 1e-9);
  // Records of two seeds merge by appending their blocks.
  ProfileRecord both = r;
  both.merge(r);
  EXPECT_EQ(both.estimate(0.0).blocks, 8);
  EXPECT_DOUBLE_EQ(both.estimate(0.0).mean.density[0][0], 2.5);
}

}  // namespace
}  // namespace gran
