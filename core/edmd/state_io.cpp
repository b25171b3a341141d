#include "core/edmd/state_io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <istream>
#include <ostream>
#include <vector>

#include "core/edmd/observers.h"

namespace gran {

void StateWriter::begin(const char* magic, int version) { out_ << magic << ' ' << version; }
void StateWriter::key(const char* name) { out_ << "\n@" << name; }
void StateWriter::line() { out_ << '\n'; }
void StateWriter::f64(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " %a", v);
  out_ << buf;
}
void StateWriter::u64(std::uint64_t v) { out_ << ' ' << v; }
void StateWriter::i64(std::int64_t v) { out_ << ' ' << v; }
void StateWriter::str(const std::string& s) {
  out_ << ' ' << s.size() << ':' << s;
}
void StateWriter::end() { out_ << "\n@end\n"; }

std::string StateReader::token() {
  std::string t;
  if (!(in_ >> t)) throw StateError("state file ends early, in section @" + section_);
  return t;
}

int StateReader::begin(const char* magic, int oldest, int newest) {
  const std::string m = token();
  if (m != magic) throw StateError("not a state file: expected \"" + std::string(magic) + "\"");
  const std::int64_t v = i64();
  if (v < oldest || v > newest) {
    throw StateError("state file version " + std::to_string(v) + ", this build reads " +
                     std::to_string(oldest) + " to " + std::to_string(newest));
  }
  version_ = static_cast<int>(v);
  return version_;
}

void StateReader::key(const char* name) {
  const std::string t = token();
  if (t != std::string("@") + name) {
    throw StateError("state file: expected section @" + std::string(name) + " after @" + section_ +
                     ", found \"" + t.substr(0, 40) + "\"");
  }
  section_ = name;
}

double StateReader::f64() {
  const std::string t = token();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0') {
    throw StateError("state file: bad number \"" + t.substr(0, 40) + "\" in section @" + section_);
  }
  return v;
}

std::uint64_t StateReader::u64() {
  const std::string t = token();
  char* end = nullptr;
  const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
  if (end == t.c_str() || *end != '\0' || t[0] == '-') {
    throw StateError("state file: bad count \"" + t.substr(0, 40) + "\" in section @" + section_);
  }
  return v;
}

std::int64_t StateReader::i64() {
  const std::string t = token();
  char* end = nullptr;
  const long long v = std::strtoll(t.c_str(), &end, 10);
  if (end == t.c_str() || *end != '\0') {
    throw StateError("state file: bad integer \"" + t.substr(0, 40) + "\" in section @" + section_);
  }
  return v;
}

std::string StateReader::str() {
  in_ >> std::ws;
  std::size_t n = 0;
  char colon = 0;
  if (!(in_ >> n >> colon) || colon != ':' || n > (1u << 20)) {
    throw StateError("state file: bad string in section @" + section_);
  }
  std::string s(n, '\0');
  if (n > 0 && !in_.read(s.data(), static_cast<std::streamsize>(n))) {
    throw StateError("state file ends inside a string in section @" + section_);
  }
  return s;
}

void StateReader::end() { key("end"); }

// ------------------------------------------------------------------ config

void write_config(StateWriter& w, const SimConfig& c) {
  w.key("config");
  w.u64(c.species.size());
  for (const SpeciesDef& s : c.species) {
    w.line();
    w.str(s.name);
    w.i64(s.count);
    w.f64(s.mass);
    w.f64(s.diameter);
  }
  w.line();
  w.f64(c.box.width);
  w.f64(c.box.height);
  w.i64(c.box.periodic_x);
  w.i64(c.box.periodic_z);
  w.i64(c.compartments);
  w.f64(c.barrier.height);
  w.f64(c.barrier.thickness);
  w.f64(c.gravity);
  w.i64(static_cast<int>(c.restitution.law));
  w.f64(c.restitution.r);
  w.f64(c.restitution.v0);
  w.f64(c.restitution.base);
  w.i64(static_cast<int>(c.drive.waveform));
  w.f64(c.drive.amplitude);
  w.f64(c.drive.frequency);
  w.i64(static_cast<int>(c.restitution.base_law));
  w.f64(c.drive.scale);
  w.f64(c.initial.temperature);
  w.i64(static_cast<int>(c.initial.layout));
  w.u64(c.seed);
  w.f64(c.grid.cell_side);
}

SimConfig read_config(StateReader& r) {
  r.key("config");
  SimConfig c;
  const std::uint64_t ns = r.u64();
  if (ns > 64) throw StateError("state file: " + std::to_string(ns) + " species");
  c.species.resize(ns);
  for (SpeciesDef& s : c.species) {
    s.name = r.str();
    s.count = static_cast<int>(r.i64());
    s.mass = r.f64();
    s.diameter = r.f64();
  }
  c.box.width = r.f64();
  c.box.height = r.f64();
  c.box.periodic_x = r.i64() != 0;
  c.box.periodic_z = r.i64() != 0;
  c.compartments = static_cast<int>(r.i64());
  c.barrier.height = r.f64();
  c.barrier.thickness = r.f64();
  c.gravity = r.f64();
  c.restitution.law = static_cast<RestitutionLaw>(r.i64());
  c.restitution.r = r.f64();
  c.restitution.v0 = r.f64();
  c.restitution.base = r.f64();
  c.drive.waveform = static_cast<Waveform>(r.i64());
  c.drive.amplitude = r.f64();
  c.drive.frequency = r.f64();
  if (r.version() >= 2) {
    const std::int64_t law = r.i64();
    if (law < 0 || law > static_cast<int>(BaseLaw::kVelocityDependent)) {
      throw StateError("state file: bad base law " + std::to_string(law));
    }
    c.restitution.base_law = static_cast<BaseLaw>(law);
    c.drive.scale = r.f64();
  } else {
    // Version 1 had no base law: its base was elastic unless restitution.base
    // said otherwise, and the drive had no scale.
    c.restitution.base_law = c.restitution.base == 1.0 ? BaseLaw::kElastic : BaseLaw::kConstant;
    c.drive.scale = 1.0;
  }
  c.initial.temperature = r.f64();
  c.initial.layout = static_cast<InitialLayout>(r.i64());
  c.seed = r.u64();
  if (r.version() >= 4) c.grid.cell_side = r.f64();  // before: adaptive (0)
  return c;
}

// --------------------------------------------------------------- observers

namespace {
void write_vec(StateWriter& w, const std::vector<double>& v) {
  w.u64(v.size());
  for (double x : v) w.f64(x);
}
void write_vec(StateWriter& w, const std::vector<std::uint64_t>& v) {
  w.u64(v.size());
  for (std::uint64_t x : v) w.u64(x);
}
void read_vec(StateReader& r, std::vector<double>& v, const char* what) {
  const std::uint64_t n = r.u64();
  if (n != v.size()) throw StateError(std::string("state file: size of ") + what + " differs");
  for (double& x : v) x = r.f64();
}
void read_vec(StateReader& r, std::vector<std::uint64_t>& v, const char* what) {
  const std::uint64_t n = r.u64();
  if (n != v.size()) throw StateError(std::string("state file: size of ") + what + " differs");
  for (std::uint64_t& x : v) x = r.u64();
}
// A vector that is either empty or of `size` numbers (the closed windows'
// sums, which exist once a window was taken).
void read_vec_or_empty(StateReader& r, std::vector<double>& v, std::size_t size,
                       const char* what) {
  const std::uint64_t n = r.u64();
  if (n != 0 && n != size) {
    throw StateError(std::string("state file: size of ") + what + " differs");
  }
  v.resize(n);
  for (double& x : v) x = r.f64();
}
// The event counts by kind. Version 7 on: the number of kinds, then each
// kind's name and count; a kind this build does not know is an error, one the
// file lacks counts 0. Before: the counts of the eleven kinds of then, in
// their order (kLegacyKinds).
void read_event_counts(StateReader& r, Observers& o) {
  static const char* const kLegacyKinds[] = {"none",      "disk_disk", "wall_left",  "wall_right",
                                             "wall_top",  "base",      "barrier",    "cell_left",
                                             "cell_right", "cell_down", "cell_up"};
  constexpr std::uint64_t kLegacy = sizeof(kLegacyKinds) / sizeof(kLegacyKinds[0]);
  const std::uint64_t n = r.u64();
  if (r.version() < 7 && n != kLegacy) {
    throw StateError("state file: " + std::to_string(n) + " event kinds, a version " +
                     std::to_string(r.version()) + " state has " + std::to_string(kLegacy));
  }
  if (n > 4 * static_cast<std::uint64_t>(kEventKinds) + kLegacy) {
    throw StateError("state file: " + std::to_string(n) + " event kinds");
  }
  for (int e = 0; e < kEventKinds; ++e) o.event_counts[e] = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const std::string name = r.version() < 7 ? kLegacyKinds[k] : r.str();
    const std::uint64_t count = r.u64();
    EventKind kind;
    if (!from_string(name, kind)) {
      throw StateError("state file: event kind '" + name + "' is unknown to this build");
    }
    o.event_counts[static_cast<int>(kind)] = count;
  }
}
}  // namespace

void write_observers(StateWriter& w, const Observers& o) {
  w.key("observers");
  w.u64(o.base_collisions);
  w.f64(o.injected);
  w.f64(o.dissipated);
  w.f64(o.energy_initial);
  w.f64(o.dp_left);
  w.f64(o.dp_right);
  w.f64(o.dp_top);
  w.f64(o.dp_base);
  w.f64(o.virial);
  w.f64(o.k_now);
  w.f64(o.k_integral);
  w.f64(o.k_last_t);
  w.u64(o.stale);
  w.u64(o.samples);
  w.f64(o.com_under);
  w.f64(o.com_over);
  w.line();
  // By name (version 7 on): a build with a kind more still reads the file.
  w.u64(kEventKinds);
  for (int e = 0; e < kEventKinds; ++e) {
    w.str(kEventKindNames[e]);
    w.u64(o.event_counts[e]);
  }
  w.line();
  write_vec(w, o.collisions);
  w.line();
  write_vec(w, o.ke_species);
  write_vec(w, o.n_species);
  w.line();
  write_vec(w, o.prof_n);
  w.line();
  write_vec(w, o.prof_ke);
  w.line();
  write_vec(w, o.hist_vx);
  w.line();
  write_vec(w, o.hist_vz);
  w.line();
  write_vec(w, o.hist_v_out);
  w.line();
  write_vec(w, o.hist_com);
  w.line();
  w.u64(o.vx_block_looks);
  write_vec(w, o.vx_marks);
  w.line();
  w.i64(o.exact ? 1 : 0);
  w.i64(o.com_exact ? 1 : 0);
  w.f64(o.weight);
  w.f64(o.looks_before);
  w.f64(o.weight_since);
  w.f64(o.com_t);
  w.f64(o.com_mx);
  w.f64(o.com_mv);
  w.f64(o.mass_total);
  w.line();
  write_vec(w, o.t_acc);
  w.line();
  write_vec(w, o.prof_pass);
  w.line();
  for (const std::vector<double>* v : {&o.closed.prof_n, &o.closed.prof_ke, &o.closed.prof_pass,
                                       &o.closed.hist_vx, &o.closed.hist_vz, &o.closed.hist_v_out}) {
    write_vec(w, *v);
    w.line();
  }
  w.f64(o.window_t0);
  w.f64(o.window_looks0);
  write_vec(w, o.window_collisions0);
}

void read_observers(StateReader& r, Observers& o) {
  r.key("observers");
  o.base_collisions = r.u64();
  o.injected = r.f64();
  o.dissipated = r.f64();
  o.energy_initial = r.f64();
  o.dp_left = r.f64();
  o.dp_right = r.f64();
  o.dp_top = r.f64();
  o.dp_base = r.f64();
  o.virial = r.f64();
  o.k_now = r.f64();
  o.k_integral = r.f64();
  o.k_last_t = r.f64();
  o.stale = r.u64();
  o.samples = r.u64();
  o.com_under = r.f64();
  o.com_over = r.f64();
  read_event_counts(r, o);
  read_vec(r, o.collisions, "collisions");
  read_vec(r, o.ke_species, "ke_species");
  read_vec(r, o.n_species, "n_species");
  read_vec(r, o.prof_n, "prof_n");
  read_vec(r, o.prof_ke, "prof_ke");
  read_vec(r, o.hist_vx, "hist_vx");
  read_vec(r, o.hist_vz, "hist_vz");
  read_vec(r, o.hist_v_out, "hist_v_out");
  read_vec(r, o.hist_com, "hist_com");
  if (r.version() < 3) {  // saved before the v_x blocks: none
    o.vx_block_looks = 0;
    o.vx_marks.clear();
    return;
  }
  o.vx_block_looks = r.u64();
  const std::uint64_t n = r.u64();
  const std::size_t size = o.vx_mark_size();
  const bool power_of_two = o.vx_block_looks > 0 && (o.vx_block_looks & (o.vx_block_looks - 1)) == 0;
  // Every complete block has its mark, and there are fewer than twice
  // kVelocityBlocks of them.
  const std::uint64_t marks = size > 0 && n % size == 0 ? n / size : UINT64_MAX;
  if (!power_of_two || marks >= 2 * kVelocityBlocks ||
      marks != o.samples / o.vx_block_looks) {
    throw StateError("state file: v_x blocks (" + std::to_string(o.vx_block_looks) +
                     " looks per block, " + std::to_string(n) + " numbers) do not fit " +
                     std::to_string(o.samples) + " looks");
  }
  o.vx_marks.resize(n);
  for (double& x : o.vx_marks) x = r.f64();
  if (r.version() < 5) return;  // saved before the exact averages: looks
  o.exact = r.i64() != 0;
  o.com_exact = r.i64() != 0;
  o.weight = r.f64();
  o.looks_before = r.f64();
  o.weight_since = r.f64();
  o.com_t = r.f64();
  o.com_mx = r.f64();
  o.com_mv = r.f64();
  o.mass_total = r.f64();
  read_vec(r, o.t_acc, "t_acc");
  for (double v : {o.weight, o.looks_before, o.weight_since, o.com_t, o.com_mx, o.com_mv,
                   o.mass_total}) {
    if (!std::isfinite(v)) throw StateError("state file: an exact-average sum is not finite");
  }
  if (o.exact && (!(o.weight > 0.0) || (o.com_exact && !(o.mass_total > 0.0)))) {
    throw StateError("state file: exact averages with a look rate " + std::to_string(o.weight) +
                     " or a total mass " + std::to_string(o.mass_total) + " that is not > 0");
  }
  // Before version 6: no passages counted, no window taken (the open window
  // is the whole run).
  if (r.version() < 6) return;
  read_vec(r, o.prof_pass, "prof_pass");
  Observers::Closed& c = o.closed;
  read_vec_or_empty(r, c.prof_n, o.prof_n.size(), "closed prof_n");
  read_vec_or_empty(r, c.prof_ke, o.prof_ke.size(), "closed prof_ke");
  read_vec_or_empty(r, c.prof_pass, o.prof_pass.size(), "closed prof_pass");
  read_vec_or_empty(r, c.hist_vx, o.hist_vx.size(), "closed hist_vx");
  read_vec_or_empty(r, c.hist_vz, o.hist_vz.size(), "closed hist_vz");
  read_vec_or_empty(r, c.hist_v_out, o.hist_v_out.size(), "closed hist_v_out");
  const bool none = c.prof_n.empty();
  for (const std::vector<double>* v : {&c.prof_ke, &c.prof_pass, &c.hist_vx, &c.hist_vz, &c.hist_v_out}) {
    if (v->empty() != none) throw StateError("state file: the closed windows' sums are partial");
  }
  o.window_t0 = r.f64();
  o.window_looks0 = r.f64();
  const std::uint64_t nc = r.u64();
  if (nc != 0 && nc != o.collisions.size()) {
    throw StateError("state file: size of window_collisions0 differs");
  }
  o.window_collisions0.resize(nc);
  for (std::uint64_t& x : o.window_collisions0) x = r.u64();
  if (!std::isfinite(o.window_t0) || !std::isfinite(o.window_looks0) || o.window_t0 < 0.0 ||
      o.window_looks0 < 0.0) {
    throw StateError("state file: the open window's start is not a finite time >= 0");
  }
  for (std::size_t i = 0; i < o.window_collisions0.size(); ++i) {
    if (o.window_collisions0[i] > o.collisions[i]) {
      throw StateError("state file: more collisions at the window's start than now");
    }
  }
}

}  // namespace gran
