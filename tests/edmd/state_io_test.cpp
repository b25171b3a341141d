// Save/restore of the whole engine state (core/edmd/state_io.h via Simulation).
#include "core/edmd/state_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>
#include <limits>
#include <fstream>
#include <sstream>

#include "core/edmd/event_queue.h"
#include "core/edmd/simulation.h"

namespace gran {
namespace {

SimConfig vibrated() {
  SimConfig c;  // the paper's Section V defaults
  c.box.width = 40.0;
  c.seed = 9;
  return c;
}

// The paper's 90 disks have one cell (all pairs): "a cell far from the
// position" is crafted on an engine of 300 disks, on cells.
SimConfig vibrated_on_cells() {
  SimConfig c = vibrated();
  c.box.width = 140.0;
  for (SpeciesDef& sd : c.species) sd.count = sd.count * 7 / 2;
  return c;
}

// state_hash() walks the same list of fields as save() and load()
// (core/edmd/simulation_state.cpp): the loaded engine hashes as the saved one
// at once, samples and observers included, and a change to any of them is
// seen.
TEST(StateIo, LoadedEngineHashesAsTheSavedOne) {
  Simulation a(vibrated());
  a.advance(120 / 47.0);
  std::stringstream saved;
  a.save(saved);
  const Simulation b = Simulation::load(saved);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  // Draining the samples changes the state, and so the hash.
  const std::uint64_t before = a.state_hash();
  ASSERT_FALSE(a.take_samples().empty());
  EXPECT_NE(a.state_hash(), before);
}

TEST(StateIo, RestoredRunContinuesBitIdentically) {
  Simulation a(vibrated());
  a.advance(150 / 47.0);
  std::stringstream saved;
  a.save(saved);
  a.advance(300 / 47.0);
  const auto tail_a = a.take_samples();

  Simulation b = Simulation::load(saved);
  EXPECT_EQ(b.time(), 150 / 47.0);
  b.advance(300 / 47.0);
  const auto tail_b = b.take_samples();

  EXPECT_EQ(a.events(), b.events());
  EXPECT_EQ(a.state_hash(), b.state_hash());
  // The samples match bit for bit; the 150 taken before the save were still
  // queued in the engine, so they are part of the saved state too.
  ASSERT_EQ(tail_a.size(), 300u);
  ASSERT_EQ(tail_b.size(), 300u);
  for (std::size_t k = 0; k < tail_b.size(); ++k) {
    EXPECT_EQ(tail_a[k].t, tail_b[k].t);
    EXPECT_EQ(tail_a[k].kinetic_total, tail_b[k].kinetic_total);
    EXPECT_EQ(tail_a[k].counts, tail_b[k].counts);
  }
  // Observers too: the tallies continue from the saved values.
  const Observables oa = a.observables(), ob = b.observables();
  EXPECT_EQ(oa.energy_injected, ob.energy_injected);
  EXPECT_EQ(oa.energy_dissipated, ob.energy_dissipated);
  EXPECT_EQ(oa.collisions, ob.collisions);
  EXPECT_EQ(oa.profiles.density, ob.profiles.density);
  EXPECT_EQ(oa.temperature, ob.temperature);
}

// The base law and the drive scale are part of the state: a restored run
// continues under the same drive.
TEST(StateIo, SavesTheBaseLawAndTheDriveScale) {
  SimConfig c = vibrated();
  c.restitution.base_law = BaseLaw::kVelocityDependent;
  c.drive.scale = 0.35;
  Simulation a(c);
  a.advance(50 / 47.0);
  std::stringstream saved;
  a.save(saved);
  const Simulation b = Simulation::load(saved);
  EXPECT_EQ(b.config().restitution.base_law, BaseLaw::kVelocityDependent);
  EXPECT_EQ(b.config().drive.scale, 0.35);
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

// A version-1 state (before the base law and the scale) still loads: its base
// was elastic unless restitution.base said otherwise, and its scale 1. The
// v1 text is made from a v2 save by dropping the two config fields.
/// Drops the v_x blocks of a version-3 state's tokens (the block length,
/// the count n and the n numbers that end the observers' section), which
/// makes the observers' part of a version-2 file.
void drop_vx_blocks(std::vector<std::string>& tok) {
  const auto samples = std::find(tok.begin(), tok.end(), "@samples") - tok.begin();
  for (auto p = samples - 1; p > 1; --p) {
    if (tok[p].find_first_not_of("0123456789") != std::string::npos) continue;
    if (p + 1 + static_cast<long>(std::stoull(tok[p])) == samples) {
      tok.erase(tok.begin() + (p - 1), tok.begin() + samples);
      return;
    }
  }
  FAIL() << "no v_x blocks before @samples";
}

// Version 5 added the sampling's averages mode (after the looks per
// sample), each disk's best pair (three numbers after the 14 of a disk's
// line) and the exact averages' state (the observers' last ten numbers for
// a run that takes looks).
void drop_version_5(std::vector<std::string>& tok) {
  const auto sampling = std::find(tok.begin(), tok.end(), "@sampling");
  ASSERT_NE(sampling, tok.end());
  ASSERT_EQ(*(sampling + 4), "1");  // looks
  tok.erase(sampling + 4);
  const auto samples = std::find(tok.begin(), tok.end(), "@samples");
  ASSERT_NE(samples, tok.end());
  ASSERT_EQ(*(samples - 1), "0");  // no per-disk times
  tok.erase(samples - 10, samples);
  const auto disks = std::find(tok.begin(), tok.end(), "@disks");
  ASSERT_NE(disks, tok.end());
  const std::size_t n = std::stoul(*(disks + 1));
  std::size_t at = (disks - tok.begin()) + 2;
  for (std::size_t i = 0; i < n; ++i) {
    tok.erase(tok.begin() + at + 14, tok.begin() + at + 17);
    at += 14;
  }
}

// Version 6 added the observers' passages and windows (Simulation::take_window):
// after the per-disk times, the passages (a count and that many numbers), the
// six sums of the closed windows (each "0" while none was taken), the open
// window's start time and looks, and its collisions at the start ("0": none).
void drop_version_6(std::vector<std::string>& tok) {
  const long samples = std::find(tok.begin(), tok.end(), "@samples") - tok.begin();
  ASSERT_EQ(tok[samples - 1], "0");  // no window collisions
  for (long k = samples - 9; k < samples - 3; ++k) ASSERT_EQ(tok[k], "0") << k;  // no window closed
  const long end = samples - 9;  // one past the passages
  for (long p = end - 1; p > 1; --p) {
    if (tok[p].find_first_not_of("0123456789") != std::string::npos) continue;
    if (p + 1 + static_cast<long>(std::stoull(tok[p])) == end) {
      tok.erase(tok.begin() + p, tok.begin() + samples);
      return;
    }
  }
  FAIL() << "no passages before @samples";
}

// Version 7 wrote the event counts by kind name: after "@observers" and its
// sixteen numbers, the number of kinds, then a name ("9:disk_disk") before
// each count. Dropping the names, and the kinds added since the eleven of
// version 6 (none of which this run met), makes the positional list of before.
constexpr int kVersion6Kinds = 11;
void drop_version_7(std::vector<std::string>& tok) {
  const auto obs = std::find(tok.begin(), tok.end(), "@observers");
  ASSERT_NE(obs, tok.end());
  const auto count = obs + 17;
  ASSERT_EQ(*count, std::to_string(kEventKinds));
  for (int k = 0; k < kEventKinds; ++k) {
    ASSERT_NE((count + 1 + k)->find(':'), std::string::npos) << *(count + 1 + k);
    tok.erase(count + 1 + k);
  }
  for (int k = kVersion6Kinds; k < kEventKinds; ++k) ASSERT_EQ(*(count + 1 + k), "0") << kEventKindNames[k];
  tok.erase(count + 1 + kVersion6Kinds, count + 1 + kEventKinds);
  *count = std::to_string(kVersion6Kinds);
}

// Version 8 added, after the grid's cell side, whether the grid is "all
// pairs" (few disks: no grid to speak of): a state of before was on cells,
// and goes on with them. The flag is dropped from a state on cells.
void drop_version_8(std::vector<std::string>& tok) {
  const auto grid = std::find(tok.begin(), tok.end(), "@grid");
  ASSERT_NE(grid, tok.end());
  ASSERT_EQ(*(grid + 2), "0") << "the state to convert must be on cells";
  tok.erase(grid + 2);
}

TEST(StateIo, ReadsVersionOneToSevenStates) {
  for (int version : {1, 2, 3, 4, 5, 6, 7}) {
    for (double base : {1.0, 0.8}) {
      // Above kAllPairsDisks (200), so that the engine is on cells as every
      // engine of those versions was: 3.5 times the paper's 90 disks and width.
      SimConfig c = vibrated_on_cells();
      c.drive.scale = 1.0;
      c.restitution.base_law = base == 1.0 ? BaseLaw::kElastic : BaseLaw::kConstant;
      c.restitution.base = base;
      SamplingDef looks;  // what the old versions took
      looks.averages = SamplingDef::Averages::kLooks;
      Simulation a(c, looks);
      a.advance(20 / 47.0);
      std::stringstream saved;
      a.save(saved);
      std::istringstream in(saved.str());
      std::vector<std::string> tok;
      for (std::string t; in >> t;) tok.push_back(t);
      ASSERT_EQ(tok[0], "gransim-state");
      ASSERT_EQ(tok[1], "8");
      tok[1] = std::to_string(version);
      drop_version_8(tok);
      if (version <= 6) drop_version_7(tok);
      if (version <= 5) drop_version_6(tok);
      if (version <= 4) drop_version_5(tok);
      // Version 4 added the grid's cell side: "@grid" and one number, and
      // the config's grid.cell_side, its last number.
      if (version <= 3) {
        const auto grid = std::find(tok.begin(), tok.end(), "@grid");
        ASSERT_NE(grid, tok.end());
        tok.erase(grid, grid + 2);
        const auto config = std::find(tok.begin(), tok.end(), "@config");
        const auto after = std::find_if(config + 1, tok.end(),
                                        [](const std::string& t) { return t.rfind('@', 0) == 0; });
        tok.erase(after - 1);
      }
      if (version <= 2) drop_vx_blocks(tok);
      if (version == 1) {
        const auto cfg = std::find(tok.begin(), tok.end(), "@config") - tok.begin();
        const std::size_t species = std::stoul(tok[cfg + 1]);
        // After the species: width height px pz compartments bh bt g law r v0 base
        // wave amplitude frequency | base_law scale | temperature layout seed.
        const std::size_t at = cfg + 2 + 4 * species + 15;
        tok.erase(tok.begin() + at, tok.begin() + at + 2);
      }
      std::string old;
      for (const std::string& t : tok) old += t + (t.rfind('@', 0) == 0 ? "\n" : " ");
      std::istringstream old_in(old);
      Simulation b = Simulation::load(old_in);
      EXPECT_EQ(b.config().restitution.base_law, c.restitution.base_law);
      EXPECT_EQ(b.config().drive.scale, 1.0);
      // Everything but the blocks came back: the histograms, and a
      // continuation that follows the original's. Not bit for bit: without
      // the saved best pairs each disk's first crossing rescans all nine
      // cells, and a pair time computed then rounds differently from the one
      // the original kept. Over one cycle (a few collisions per disk) such
      // 1e-16 differences grow to far below 1e-6 cm (measured: 4e-14 cm).
      EXPECT_EQ(b.observables().vx[0][0].counts, a.observables().vx[0][0].counts);
      EXPECT_EQ(b.observables().vx_blocks[0][0].empty(), version <= 2);
      EXPECT_FALSE(a.observables().vx_blocks[0][0].empty());
      a.advance(a.time() + 1 / 47.0);
      b.advance(b.time() + 1 / 47.0);
      EXPECT_TRUE(b.check_invariants().empty());
      const Snapshot sa = a.snapshot(), sb = b.snapshot();
      ASSERT_EQ(sa.disks.size(), sb.disks.size());
      double worst = 0.0;
      for (std::size_t i = 0; i < sa.disks.size(); ++i) {
        worst = std::max({worst, std::fabs(sa.disks[i].x - sb.disks[i].x),
                          std::fabs(sa.disks[i].z - sb.disks[i].z)});
      }
      EXPECT_LT(worst, 1e-6) << "version " << version;
    }
  }
}

// A state written before the event counts went by name (version 6: the
// fuzz corpus's, written on 2026-12-22 before the change) loads and runs on;
// in a version-7 file a kind this build does not know is refused by name,
// and a kind the file does not list counts 0 (a file from before that kind).
// The state fuzzer's find (tests/fuzz/corpus/state/disk-outside-its-cell.state):
// every field in range, but a disk 1.1 cm outside the row of its cell, one
// cell away, which the field checks admit (the crossing hysteresis). It
// loaded, and broke the engine's invariants; it is refused now (its disk's
// next event also comes after its next crossing, which is checked first).
// And the second find (event-after-crossing.state, 2026-12-24): every disk
// in its cell, but disk 8's next event stored 1 s after its next cell
// crossing; it loaded, and the disk flew out of its cell unseen.
TEST(StateIo, AStateBreakingTheInvariantsIsRefused) {
  for (const char* name : {"disk-outside-its-cell.state", "event-after-crossing.state"}) {
    std::ifstream in(std::string(GRAN_SOURCE_DIR) + "/tests/fuzz/corpus/state/" + name);
    ASSERT_TRUE(in.good()) << name;
    try {
      (void)Simulation::load(in);
      ADD_FAILURE() << name << " loaded";
    } catch (const StateError& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("invariants do not hold") != std::string::npos ||
                  what.find("after its next cell crossing") != std::string::npos)
          << name << ": " << what;
    }
  }
}

TEST(StateIo, EventCountsByNameKeepOldStatesReadable) {
  std::ifstream old(std::string(GRAN_SOURCE_DIR) + "/tests/fuzz/corpus/state/windows.state");
  ASSERT_TRUE(old.good());
  Simulation b = Simulation::load(old);
  b.advance(b.time() + 0.05);
  EXPECT_TRUE(b.check_invariants().empty());
  EXPECT_GT(b.observables().events_by_kind.size(), 0u);

  Simulation a(vibrated());
  a.advance(10 / 47.0);
  std::stringstream saved;
  a.save(saved);
  const std::string text = saved.str();
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  };
  std::istringstream unknown(replace(" 7:cell_up ", " 8:cell_out "));
  try {
    Simulation::load(unknown);
    ADD_FAILURE() << "an unknown kind was accepted";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("'cell_out' is unknown"), std::string::npos) << e.what();
  }
  // The last kind left out (as a file written before it was added): one kind
  // fewer listed, and that one counts 0.
  const std::string last = kEventKindNames[kEventKinds - 1];
  const std::string last_token = " " + std::to_string(last.size()) + ":" + last + " ";
  const std::size_t at = text.find(last_token);
  ASSERT_NE(at, std::string::npos);
  std::string fewer = text;
  const std::size_t count_end = fewer.find_first_of(" \n", at + last_token.size());
  fewer.erase(at, count_end - at);
  const std::string n_token = " " + std::to_string(kEventKinds) + " ";
  const std::size_t n_at = fewer.rfind(n_token, fewer.find("4:none"));
  ASSERT_NE(n_at, std::string::npos);
  fewer.replace(n_at, n_token.size(), " " + std::to_string(kEventKinds - 1) + " ");
  std::istringstream in(fewer);
  const Simulation c = Simulation::load(in);
  bool seen = false;
  for (const auto& [name, count] : c.observables().events_by_kind) {
    if (name != last) continue;
    seen = true;
    EXPECT_EQ(count, 0u);
  }
  EXPECT_TRUE(seen);
}

// A state file is input: crafted values are refused with a StateError, not
// trusted (each of these crashed the server, corrupted its heap or hung a
// worker before the checks). Each case edits one token of a real save.
void expect_crafted_states_refused(const SimConfig& config, bool on_cells) {
  Simulation a(config);
  a.advance(30 / 47.0);
  std::stringstream saved;
  a.save(saved);
  const std::string text = saved.str();
  // The disk lines follow "@disks N": species x z vx vz t counter cell
  // event_time partner counter kind part base_vb.
  std::istringstream in(text);
  std::vector<std::string> tok;
  for (std::string t; in >> t;) tok.push_back(t);
  const auto at = std::find(tok.begin(), tok.end(), "@disks") - tok.begin();
  ASSERT_LT(static_cast<std::size_t>(at), tok.size());
  const std::size_t disk0 = at + 2;  // after "@disks" and N
  auto with = [&](std::size_t offset, const std::string& value) {
    std::vector<std::string> t = tok;
    t[disk0 + offset] = value;
    std::string out;
    for (const std::string& x : t) out += x + (x.rfind('@', 0) == 0 ? "\n" : " ");
    return out;
  };
  // Disk 0 gets a disk-disk event so that its partner index is read.
  auto with_partner = [&](const std::string& partner) {
    std::vector<std::string> t = tok;
    t[disk0 + 11] = std::to_string(static_cast<int>(EventKind::kDiskDisk));
    t[disk0 + 9] = partner;
    std::string out;
    for (const std::string& x : t) out += x + (x.rfind('@', 0) == 0 ? "\n" : " ");
    return out;
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"species 65535", with(0, "65535")},
      {"species 7", with(0, "7")},
      {"x NaN", with(1, "nan")},
      {"z far below the base", with(2, "-0x1.eabp+12")},
      {"vx inf", with(3, "inf")},
      {"local time in the future", with(5, "0x1p+40")},
      {"a cell the grid has not", with(7, "4000000000")},
      {"event time -inf", with(8, "-inf")},
      // Its next event put off by 2^40 s: it would fly through the base,
      // a wall or another disk unseen (with one cell no crossing bounds it).
      {"event put off past its next contact", with(8, "0x1p+40")},
      {"event kind 200", with(11, "200")},
      {"partner 4e9", with_partner("4000000000")},
      {"partner itself", with_partner("0")},
  };
  std::vector<std::pair<std::string, std::string>> all = cases;
  if (on_cells) all.emplace_back("cell far from the position", with(7, "0"));
  for (const auto& [what, state] : all) {
    SCOPED_TRACE(what);
    std::istringstream s(state);
    EXPECT_THROW(Simulation::load(s), StateError);
  }
  // The untouched text still loads.
  std::istringstream good(text);
  EXPECT_NO_THROW(Simulation::load(good));
}

TEST(StateIo, RefusesCraftedIndicesCountsAndTimes) {
  expect_crafted_states_refused(vibrated(), false);
  expect_crafted_states_refused(vibrated_on_cells(), true);
}

TEST(StateIo, RestoreKeepsAPendingDriveChange) {
  Simulation a(vibrated());
  a.advance(10.3 / 47.0);
  a.set_drive(0.25, 40.0);  // takes effect at phase 0.5, after the save
  std::stringstream saved;
  a.save(saved);
  a.advance(0.5);
  Simulation b = Simulation::load(saved);
  b.advance(0.5);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_EQ(b.config().drive.frequency, 40.0);
}

TEST(StateIo, RejectsAFileThatIsNotAState) {
  std::stringstream junk("hello world");
  EXPECT_THROW(Simulation::load(junk), StateError);
  Simulation a(vibrated());
  std::stringstream saved;
  a.save(saved);
  std::string text = saved.str();
  text.resize(text.size() / 2);  // truncated
  std::stringstream cut(text);
  EXPECT_THROW(Simulation::load(cut), StateError);
}

TEST(StateIo, HexFloatsRoundTripEveryDouble) {
  const double values[] = {0.1, -1e-310, 1.0 / 3.0, 6.02e23, -0.0,
                           std::numeric_limits<double>::infinity()};
  std::stringstream s;
  StateWriter w(s);
  w.begin("test", 3);
  w.key("values");
  for (double v : values) w.f64(v);
  w.str("two words");
  w.end();
  StateReader r(s);
  r.begin("test", 3, 3);
  r.key("values");
  for (double v : values) {
    const double got = r.f64();
    EXPECT_EQ(std::memcmp(&got, &v, sizeof v), 0) << v;
  }
  EXPECT_EQ(r.str(), "two words");
  r.end();
}

}  // namespace
}  // namespace gran
