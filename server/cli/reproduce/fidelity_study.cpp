// gransim reproduce --figure fidelity-study: see server/cli/reproduce/fidelity_study.h.
#include "server/cli/reproduce/fidelity_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/analysis/control_parameter.h"
#include "core/analysis/recorded_run.h"
#include "core/analysis/residence.h"
#include "core/util/format.h"
#include "core/util/parallel.h"
#include "server/cli/reproduce/reproduce_runs.h"
#include "server/cli/reproduce/reproduce_sweep.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/observables_json.h"
#include "server/io/presets.h"

namespace gran {

namespace {

using ojson = nlohmann::ordered_json;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A normal run takes 150-300 events per cycle; a bed near collapse far more.
constexpr double kMaxEventsPerCycle = 20000.0;
// distribu read with our conjecture: A = 0.4 sigma (the caption prints 0.8).
constexpr double kConjectureAmplitudeSigma = 0.4;

// The paper's figpdv v_x^rms in the order of CalibrationPoint::v.
const std::array<double, 4> kPaperSpeeds = PaperVelocities{}.speeds();
const char* const kSpeedNames[4] = {"full light", "full heavy", "empty light", "empty heavy"};

std::array<double, 4> speeds_of(const VelocityMeasures& v) {
  return {v.side[kFull][0].v_rms, v.side[kFull][1].v_rms, v.side[kEmpty][0].v_rms,
          v.side[kEmpty][1].v_rms};
}

std::vector<std::string> panel_presets() {
  std::vector<std::string> out;
  for (const PanelClaim& c : panel_claims())
    if (std::find(out.begin(), out.end(), c.preset) == out.end()) out.push_back(c.preset);
  return out;
}

enum class RunKind { kPanel, kDistribu, kReference };

// One run. distribu and its reference run at the caption's amplitude with
// `scale` chosen so that scale * A is the model's half stroke (only that
// product enters the dynamics), so that both readings share their runs.
struct RunSpec {
  std::string preset;
  RunKind kind = RunKind::kPanel;
  StudyFamily family;
  double scale = 1.0;
  std::uint64_t seed = 1;
  double cycles = 0.0;

  std::string key() const {
    const char* k = kind == RunKind::kPanel      ? "panel"
                    : kind == RunKind::kDistribu ? "distribu"
                                                 : "reference";
    return preset + "/" + k + "/" + family_name(family) + "/" + shortest(scale) + "/" +
           std::to_string(seed) + "/" + shortest(cycles);
  }
};

struct StudyRun {
  std::string error;
  bool features_ok = false;
  PanelFeatures features;
  // distribu
  FullEmptyRecord full_empty;
  std::vector<ResidenceInterval> intervals;
  Histogram com;
  double barrier_height = 0.0, m1 = 0.0, m2 = 0.0, r = 0.0;
  // reference
  ProfileRecord box_profiles;
  double wall = 0.0, cycles = 0.0;
  std::uint64_t events = 0;
};

// ------------------------------------------------------------ point files

double number_at(const json& j, const char* key) {
  const json& v = j.at(key);
  return v.is_null() ? kNaN : v.get<double>();
}

json profile_record_json(const ProfileRecord& p) {
  json blocks = json::array();
  for (const ProfileBlock& b : p.blocks)
    blocks.push_back({{"looks", b.looks},
                      {"occupancy", b.occupancy},
                      {"kinetic", b.kinetic},
                      {"passages", b.passages}});
  return {{"z", p.z}, {"bin_area", p.bin_area}, {"blocks", blocks}};
}

ProfileRecord profile_record_from_json(const json& j) {
  ProfileRecord p;
  p.z = j.at("z").get<std::vector<double>>();
  p.bin_area = j.at("bin_area").get<double>();
  for (const json& b : j.at("blocks")) {
    ProfileBlock k;
    k.looks = b.at("looks").get<double>();
    k.occupancy = b.at("occupancy").get<std::vector<std::vector<double>>>();
    k.kinetic = b.at("kinetic").get<std::vector<std::vector<double>>>();
    k.passages = b.at("passages").get<std::vector<std::vector<double>>>();
    p.blocks.push_back(std::move(k));
  }
  return p;
}

// A StudyRun as its point file keeps it (every field the scorecards read,
// doubles exact, NaN as null).
json study_run_json(const StudyRun& r) {
  const PanelFeatures& f = r.features;
  json j{{"error", r.error},
         {"features_ok", r.features_ok},
         {"features",
          {{"samples", f.samples},
           {"mean", json_number<json>(f.mean)},
           {"decided", json_number<json>(f.decided)},
           {"switches", f.switches},
           {"lead",
            {{"switches", f.lead.switches},
             {"light_first", f.lead.light_first},
             {"median_lead", json_number<json>(f.lead.median_lead)}}},
           {"regime_ok", f.regime_ok},
           {"regime", static_cast<int>(f.regime)}}}};
  const FullEmptyRecord& fe = r.full_empty;
  json vx = json::array();
  for (const auto& side : fe.vx)
    for (const Histogram& h : side) vx.push_back(histogram_json(h));
  json windows = json::array();
  for (const FullCompartmentSample& w : fe.windows)
    windows.push_back({w.light, w.T1, w.T2, w.M11, w.M12, w.M22, w.duration});
  j["full_empty"] = {{"vx", vx},
                     {"full", profile_record_json(fe.full)},
                     {"windows", windows},
                     {"windows_full", fe.windows_full},
                     {"windows_split", fe.windows_split}};
  json intervals = json::array();
  for (const ResidenceInterval& i : r.intervals)
    intervals.push_back({i.start, i.end, static_cast<int>(i.side), i.censored_start, i.censored_end});
  j["intervals"] = intervals;
  j["com"] = histogram_json(r.com);
  j["constants"] = {r.barrier_height, r.m1, r.m2, r.r};
  j["box_profiles"] = profile_record_json(r.box_profiles);
  j["wall"] = r.wall;
  j["cycles"] = r.cycles;
  j["events"] = r.events;
  return j;
}

StudyRun study_run_from_json(const json& j) {
  StudyRun r;
  r.error = j.at("error").get<std::string>();
  r.features_ok = j.at("features_ok").get<bool>();
  const json& f = j.at("features");
  r.features.samples = f.at("samples").get<std::size_t>();
  r.features.mean = number_at(f, "mean");
  r.features.decided = number_at(f, "decided");
  r.features.switches = f.at("switches").get<int>();
  const json& lead = f.at("lead");
  r.features.lead.switches = lead.at("switches").get<int>();
  r.features.lead.light_first = lead.at("light_first").get<int>();
  r.features.lead.median_lead = number_at(lead, "median_lead");
  r.features.regime_ok = f.at("regime_ok").get<bool>();
  r.features.regime = static_cast<RegimeLabel>(f.at("regime").get<int>());
  const json& fe = j.at("full_empty");
  const json& vx = fe.at("vx");
  for (int side = 0; side < 2; ++side)
    for (int mu = 0; mu < 2; ++mu) r.full_empty.vx[side][mu] = histogram_from_json(vx.at(2 * side + mu));
  r.full_empty.full = profile_record_from_json(fe.at("full"));
  for (const json& w : fe.at("windows")) {
    r.full_empty.windows.push_back({w.at(0).get<int>(), w.at(1).get<double>(), w.at(2).get<double>(),
                                    w.at(3).get<double>(), w.at(4).get<double>(),
                                    w.at(5).get<double>(), w.at(6).get<double>()});
  }
  r.full_empty.windows_full = fe.at("windows_full").get<int>();
  r.full_empty.windows_split = fe.at("windows_split").get<int>();
  for (const json& i : j.at("intervals")) {
    ResidenceInterval v;
    v.start = i.at(0).get<double>();
    v.end = i.at(1).get<double>();
    v.side = static_cast<Side>(i.at(2).get<int>());
    v.censored_start = i.at(3).get<bool>();
    v.censored_end = i.at(4).get<bool>();
    r.intervals.push_back(v);
  }
  r.com = histogram_from_json(j.at("com"));
  const json& c = j.at("constants");
  r.barrier_height = c.at(0).get<double>();
  r.m1 = c.at(1).get<double>();
  r.m2 = c.at(2).get<double>();
  r.r = c.at(3).get<double>();
  r.box_profiles = profile_record_from_json(j.at("box_profiles"));
  r.wall = j.at("wall").get<double>();
  r.cycles = j.at("cycles").get<double>();
  r.events = j.at("events").get<std::uint64_t>();
  return r;
}

// ------------------------------------------------------------ the runs

// The preset document of a run: the family's waveform and base law, the
// scale; distribu and its reference at the caption's amplitude.
json run_doc(const PresetStore& store, const RunSpec& s) {
  json doc = store.load(s.preset);
  doc["seed"] = s.seed;
  doc["drive"]["waveform"] = to_string(s.family.waveform);
  doc["restitution"]["base_law"] = to_string(s.family.law);
  doc["drive"]["scale"] = s.scale;
  if (s.kind != RunKind::kPanel && doc.contains("caption") &&
      doc["caption"].contains("amplitude_printed")) {
    doc["drive"]["amplitude"] = doc["caption"]["amplitude_printed"];
  }
  if (s.kind == RunKind::kReference) {
    doc["compartments"] = 1;
    doc["box"]["width"] = doc["box"]["width"].get<double>() / 2.0;
  }
  return doc;
}

StudyRun execute(const RunSpec& s, const json& doc) {
  StudyRun out;
  try {
    const SimConfig cfg = sim_config_from_json(doc);
    RecordOptions ro;
    ro.max_events_per_cycle = kMaxEventsPerCycle;
    ro.cycles = s.cycles;
    if (s.kind != RunKind::kPanel) {
      ro.full_empty = s.kind == RunKind::kDistribu;
      ro.box_profiles = s.kind == RunKind::kReference;
      ro.discard_cycles = std::min(1000.0, 0.05 * ro.cycles);
    }
    RecordedRun run = record_run(cfg, ro);
    out.error = run.error;
    out.wall = run.wall_seconds;
    out.cycles = run.cycles;
    out.events = run.events;
    if (s.kind == RunKind::kReference) {
      out.box_profiles = std::move(run.box_profiles);
      return out;
    }
    try {
      out.features = panel_features(run.series, s.kind == RunKind::kDistribu ? 0.05 : 0.25);
      out.features_ok = true;
    } catch (const std::exception&) {
      out.features_ok = false;
    }
    if (s.kind == RunKind::kDistribu) {
      out.full_empty = std::move(run.full_empty);
      out.intervals = residence_intervals(harden(run.series, 1, 0.8, true));
      out.com = run.observables.center_of_mass_x;
      out.barrier_height = cfg.barrier.height;
      out.m1 = cfg.species[0].mass;
      out.m2 = cfg.species[1].mass;
      out.r = cfg.restitution.r;
    }
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

class RunCache {
 public:
  RunCache(const FidelityStudyOptions& opt, const PresetStore& store) : opt_(opt), store_(store) {}

  /// Queues a run; `fitting`: a calibration or scan run, whose seed the
  /// validation must not use.
  void need(const RunSpec& s, bool fitting) {
    if (fitting) fit_seeds_.insert(s.seed);
    const std::string k = s.key();
    if (runs_.count(k) || queued_.count(k)) return;
    queued_.insert(k);
    pending_.push_back(s);
  }

  /// Runs what need() queued, longest first: batch K is a sweep in
  /// OUT/fidelity_study_runs/batch-KK.
  void run_pending() {
    std::vector<RunSpec> todo;
    todo.swap(pending_);
    queued_.clear();
    std::stable_sort(todo.begin(), todo.end(),
                     [](const RunSpec& a, const RunSpec& b) { return a.cycles > b.cycles; });
    ++batches_;
    if (todo.empty()) return;
    std::vector<json> docs;
    std::vector<std::string> keys;
    for (const RunSpec& r : todo) {
      docs.push_back(run_doc(store_, r));
      keys.push_back(r.key());
    }
    SweepSpec spec;
    spec.base = docs;  // the batch's configs identify it, with the run lengths
    double longest = 0.0;
    for (const RunSpec& r : todo) longest = std::max(longest, r.cycles);
    spec.length.cycles = longest;
    std::string lengths;
    for (const RunSpec& r : todo) lengths += shortest(r.cycles) + ",";
    spec.analysis = "gransim reproduce fidelity-study 1: record_run of each run (cycles " + lengths +
                    "), its scorecard features, full/empty record, residence intervals and "
                    "profile records";
    spec.runner = [todo](const SweepPoint& point, std::ostream& out) {
      const StudyRun run = execute(todo[point.id], point.doc);
      out << study_run_json(run).dump() << "\n";
      PointOutcome o;
      o.id = point.id;
      o.ok = o.file_written = true;
      o.message = run.error;
      return o;
    };
    const std::vector<SweepPoint> points = listed_points(spec, docs, keys);
    char name[32];
    std::snprintf(name, sizeof name, "batch-%02d", batches_);
    const SweepFiles got = run_reproduce_sweep(spec, points, opt_.out / "fidelity_study_runs" / name,
                                               opt_.jobs, opt_.progress);
    for (std::size_t k = 0; k < todo.size(); ++k) {
      auto run = std::make_shared<StudyRun>();
      if (got.files[k].is_object()) {
        try {
          *run = study_run_from_json(got.files[k]);
        } catch (const json::exception& e) {
          run->error = points[k].file + ": not a fidelity-study run (" + e.what() + ")";
        }
      } else {
        run->error = got.errors[k];
      }
      runs_[todo[k].key()] = run;
    }
    total_ += static_cast<int>(todo.size());
  }

  const StudyRun& get(const RunSpec& s) const {
    const auto it = runs_.find(s.key());
    if (it == runs_.end()) throw std::logic_error("fidelity study: run not done: " + s.key());
    return *it->second;
  }

  int total() const { return total_; }
  const std::set<std::uint64_t>& fit_seeds() const { return fit_seeds_; }

 private:
  const FidelityStudyOptions& opt_;
  const PresetStore& store_;
  std::map<std::string, std::shared_ptr<StudyRun>> runs_;
  std::set<std::string> queued_;
  std::vector<RunSpec> pending_;
  std::set<std::uint64_t> fit_seeds_;
  int total_ = 0;
  int batches_ = 0;
};

// ------------------------------------------------------------ models

// The caption's amplitude of distribu, cm, and sigma.
struct DistribuCaption {
  double printed = 0.0;
  double sigma = 0.0;
};

DistribuCaption distribu_caption(const PresetStore& store) {
  const json doc = store.load("distribu");
  const SimConfig c = sim_config_from_json(doc);
  DistribuCaption d;
  d.sigma = c.mean_diameter();
  d.printed = doc.contains("caption") && doc["caption"].contains("amplitude_printed")
                  ? doc["caption"]["amplitude_printed"].get<double>()
                  : c.drive.amplitude;
  return d;
}

// The scale at which distribu, run at its caption's amplitude, has the
// model's half stroke.
double distribu_scale(const StudyModel& m, const DistribuCaption& cap) {
  if (!m.distribu_conjecture) return m.scale;
  return m.scale * kConjectureAmplitudeSigma * cap.sigma / cap.printed;
}

struct Lengths {
  double panel = 0.0, snapshot = 0.0, distribu = 0.0;
};

void need_model(RunCache& cache, const StudyModel& m, const DistribuCaption& cap,
                const std::vector<std::uint64_t>& seeds, const Lengths& len, bool fitting) {
  for (std::uint64_t seed : seeds) {
    for (const std::string& p : panel_presets()) {
      cache.need({p, RunKind::kPanel, m.family, m.scale, seed,
                  p == "snapshot" ? len.snapshot : len.panel},
                 fitting);
    }
    const double d = distribu_scale(m, cap);
    cache.need({"distribu", RunKind::kDistribu, m.family, d, seed, len.distribu}, fitting);
    cache.need({"distribu", RunKind::kReference, m.family, d, seed, len.distribu}, fitting);
  }
}

// distribu's document as the model runs it (for its departures).
SimConfig model_distribu_config(const PresetStore& store, const StudyModel& m,
                                const DistribuCaption& cap, json& doc) {
  doc = store.load("distribu");
  doc["drive"]["waveform"] = to_string(m.family.waveform);
  doc["restitution"]["base_law"] = to_string(m.family.law);
  doc["drive"]["scale"] = m.scale;
  doc["drive"]["amplitude"] = m.distribu_conjecture ? kConjectureAmplitudeSigma * cap.sigma : cap.printed;
  return sim_config_from_json(doc);
}

ScoredModel score_model(const RunCache& cache, const PresetStore& store, const StudyModel& m,
                        const DistribuCaption& cap, const std::vector<std::uint64_t>& seeds,
                        const Lengths& len) {
  ScoredModel out;
  out.model = m;
  out.seeds = seeds;
  json doc;
  out.departures = drive_departures(model_distribu_config(store, m, cap, doc), doc);
  {
    json c = store.load("panels4-C");
    c["drive"]["waveform"] = to_string(m.family.waveform);
    c["drive"]["scale"] = m.scale;
    const SimConfig cfg = sim_config_from_json(c);
    out.R_effective_factor = effective_control_parameter_R(cfg) / control_parameter_R(cfg);
  }
  ScorecardInput in;
  for (const std::string& p : panel_presets()) {
    std::vector<PanelFeatures>& list = in.panels[p];
    for (std::uint64_t seed : seeds) {
      const StudyRun& r = cache.get({p, RunKind::kPanel, m.family, m.scale, seed,
                                     p == "snapshot" ? len.snapshot : len.panel});
      // A run that failed (stall, event budget) is kept only if it has
      // features; the claim then rests on what it showed before failing.
      if (r.features_ok) list.push_back(r.features);
    }
    if (list.empty()) in.panels.erase(p);
  }
  const double d = distribu_scale(m, cap);
  std::vector<DistribuRunParts> parts;
  std::vector<const ProfileRecord*> refs;
  double h = 0.0, m1 = 0.0, m2 = 0.0, r = 0.0;
  for (std::uint64_t seed : seeds) {
    const StudyRun& dr = cache.get({"distribu", RunKind::kDistribu, m.family, d, seed, len.distribu});
    const StudyRun& ref = cache.get({"distribu", RunKind::kReference, m.family, d, seed, len.distribu});
    if (!dr.error.empty() && dr.full_empty.windows_full == 0) continue;
    parts.push_back({&dr.full_empty, &dr.intervals, &dr.com});
    h = dr.barrier_height, m1 = dr.m1, m2 = dr.m2, r = dr.r;
    if (ref.error.empty()) refs.push_back(&ref.box_profiles);
  }
  pool_distribu(in, parts, refs, h, m1, m2, r);
  out.items = score(in);
  out.score = score_total(out.items);
  out.scored = scored_items(out.items);
  out.speeds = speeds_of(in.velocities);
  CalibrationPoint p;
  p.v = out.speeds;
  bool finite = true;
  for (double v : out.speeds) finite = finite && v > 0.0;
  out.cost = finite ? calibration_cost(p, kPaperSpeeds) : kNaN;
  return out;
}

// distribu's four speeds at scale d, pooled over the calibration seeds.
CalibrationPoint calibration_point(const RunCache& cache, const StudyFamily& fam, double d,
                                   const FidelityStudyOptions& opt) {
  FullEmptyRecord pooled;
  bool ok = true;
  for (std::uint64_t seed : opt.calibration_seeds) {
    const StudyRun& r =
        cache.get({"distribu", RunKind::kDistribu, fam, d, seed, opt.calibration_cycles});
    ok = ok && r.full_empty.windows_full > 0;
    pooled.merge(r.full_empty);
  }
  CalibrationPoint p;
  p.scale = d;
  p.v = speeds_of(velocity_measures(pooled));
  if (!ok) p.v.fill(kNaN);
  return p;
}

void need_calibration(RunCache& cache, const StudyFamily& fam, double d,
                      const FidelityStudyOptions& opt) {
  for (std::uint64_t seed : opt.calibration_seeds)
    cache.need({"distribu", RunKind::kDistribu, fam, d, seed, opt.calibration_cycles}, true);
}

// Calibrates every family: the ladder, its refinements, the fit, the run at the fit.
std::vector<FamilyCalibration> calibrate(RunCache& cache, const FidelityStudyOptions& opt) {
  std::vector<std::vector<double>> ladders(opt.families.size(), opt.calibration_scales);
  for (auto& l : ladders) std::sort(l.begin(), l.end());
  const double q = opt.calibration_scales.size() >= 2
                       ? std::pow(ladders[0].back() / ladders[0].front(),
                                  1.0 / (ladders[0].size() - 1.0))
                       : 2.0;
  auto best_of = [&](std::size_t f) {
    double best = kNaN, cost = std::numeric_limits<double>::infinity();
    for (double d : ladders[f]) {
      const CalibrationPoint p = calibration_point(cache, opt.families[f], d, opt);
      bool finite = true;
      for (double v : p.v) finite = finite && v > 0.0;
      if (finite && calibration_cost(p, kPaperSpeeds) < cost) {
        cost = calibration_cost(p, kPaperSpeeds);
        best = d;
      }
    }
    return best;
  };
  for (int round = 0; round <= opt.calibration_rounds; ++round) {
    for (std::size_t f = 0; f < opt.families.size(); ++f)
      for (double d : ladders[f]) need_calibration(cache, opt.families[f], d, opt);
    cache.run_pending();
    if (round == opt.calibration_rounds) break;
    // Refine around each family's best point; extend the ladder at its ends.
    const double step = std::pow(q, 1.0 / std::pow(2.0, round + 1));
    for (std::size_t f = 0; f < opt.families.size(); ++f) {
      std::vector<double>& l = ladders[f];
      const double b = best_of(f);
      if (!std::isfinite(b)) continue;
      std::vector<double> add = {b * step, b / step};
      if (b == l.front()) add.push_back(b / q);
      if (b == l.back()) add.push_back(b * q);
      for (double d : add) {
        const double rounded = std::stod(significant(d, 4));
        if (rounded > 0.0 && rounded <= 10.0 && std::find(l.begin(), l.end(), rounded) == l.end())
          l.push_back(rounded);
      }
      std::sort(l.begin(), l.end());
    }
  }
  std::vector<FamilyCalibration> out;
  for (std::size_t f = 0; f < opt.families.size(); ++f) {
    FamilyCalibration c;
    c.family = opt.families[f];
    for (double d : ladders[f]) c.points.push_back(calibration_point(cache, c.family, d, opt));
    c.fit = fit_calibration(c.points, kPaperSpeeds);
    if (std::isfinite(c.fit.scale)) {
      c.fit.scale = std::stod(significant(c.fit.scale, 4));
      need_calibration(cache, c.family, c.fit.scale, opt);
    }
    out.push_back(c);
  }
  cache.run_pending();
  for (FamilyCalibration& c : out) {
    c.at_fit.v.fill(kNaN);
    c.cost = kNaN;
    if (!std::isfinite(c.fit.scale)) continue;
    c.at_fit = calibration_point(cache, c.family, c.fit.scale, opt);
    bool finite = true;
    for (double v : c.at_fit.v) finite = finite && v > 0.0;
    if (finite) c.cost = calibration_cost(c.at_fit, kPaperSpeeds);
  }
  return out;
}

// ------------------------------------------------------------ reports

std::string seed_list(const std::vector<std::uint64_t>& seeds) {
  std::string s;
  for (std::uint64_t x : seeds) s += (s.empty() ? "" : ", ") + std::to_string(x);
  return s;
}

std::string pass_string(const ScoredModel& m) {
  std::string s;
  for (const ScoreItem& i : m.items) s += !i.scored ? '-' : i.pass ? 'Y' : '.';
  return s;
}

ojson scored_json(const ScoredModel& m) {
  ojson items = ojson::array();
  for (const ScoreItem& i : m.items)
    items.push_back({{"item", i.number},
                     {"claim", i.claim},
                     {"pass", i.pass},
                     {"scored", i.scored},
                     {"measured", i.measured}});
  ojson speeds = ojson::array();
  for (double v : m.speeds) speeds.push_back(json_number<ojson>(v));
  return {{"name", m.model.name()},
          {"waveform", to_string(m.model.family.waveform)},
          {"base_law", to_string(m.model.family.law)},
          {"distribu_amplitude_sigma", m.model.distribu_conjecture ? kConjectureAmplitudeSigma : 0.8},
          {"scale", m.model.scale},
          {"null_baseline", m.model.null_baseline},
          {"departures", m.departures},
          {"seeds", m.seeds},
          {"score", m.score},
          {"scored_items", m.scored},
          {"vx_rms", speeds},
          {"calibration_cost", json_number<ojson>(m.cost)},
          {"R_effective_over_R_caption", m.R_effective_factor},
          {"items", items}};
}

}  // namespace

std::string family_name(const StudyFamily& f) {
  return std::string(to_string(f.waveform)) + "/" + to_string(f.law);
}

std::string StudyModel::name() const {
  if (null_baseline) return "printed reading (null baseline)";
  return family_name(family) + ", distribu " + (distribu_conjecture ? "0.4" : "0.8") + " sigma";
}

bool better_model(const ScoredModel& a, const ScoredModel& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.departures.size() != b.departures.size()) return a.departures.size() < b.departures.size();
  const bool ta = a.model.family.waveform == Waveform::kTriangle;
  const bool tb = b.model.family.waveform == Waveform::kTriangle;
  if (ta != tb) return ta;
  const double ca = std::isfinite(a.cost) ? a.cost : std::numeric_limits<double>::infinity();
  const double cb = std::isfinite(b.cost) ? b.cost : std::numeric_limits<double>::infinity();
  return ca < cb;
}

FidelityStudyResult run_fidelity_study(const FidelityStudyOptions& in) {
  FidelityStudyOptions opt = in;
  if (opt.out.empty()) throw std::invalid_argument("--out: an output directory is required");
  for (double c : {opt.calibration_cycles, opt.panel_cycles, opt.snapshot_cycles, opt.distribu_cycles}) {
    if (!(c >= 1000.0)) {
      throw std::invalid_argument("fidelity study: run lengths must be at least 1000 cycles, got " +
                                  shortest(c));
    }
  }
  if (opt.calibration_seeds.empty() || opt.validation_seeds.empty())
    throw std::invalid_argument("fidelity study: calibration and validation seeds are needed");
  if (opt.families.empty()) throw std::invalid_argument("fidelity study: no family");
  if (opt.calibration_scales.size() < 2)
    throw std::invalid_argument("fidelity study: the calibration ladder needs two scales at least");
  if (opt.calibration_rounds < 0 || opt.calibration_rounds > 8)
    throw std::invalid_argument("fidelity study: calibration rounds " +
                                std::to_string(opt.calibration_rounds) + ": allowed 0 to 8");
  for (const std::vector<double>* list : {&opt.calibration_scales, &opt.scan_scales}) {
    for (double s : *list) {
      if (!(s > 0.0 && s <= 10.0))
        throw std::invalid_argument("fidelity study: scale " + shortest(s) + " outside (0, 10]");
    }
  }
  // The validation seeds are held out: no calibration or scan run may use one.
  for (std::uint64_t s : opt.validation_seeds) {
    const bool in_cal = std::count(opt.calibration_seeds.begin(), opt.calibration_seeds.end(), s) > 0;
    const bool in_scan = !opt.scan_scales.empty() &&
                         std::count(opt.scan_seeds.begin(), opt.scan_seeds.end(), s) > 0;
    if (in_cal || in_scan) {
      throw std::invalid_argument("--validation-seeds: seed " + std::to_string(s) + " is also a " +
                                  (in_cal ? "calibration" : "scan") +
                                  " seed; the validation seeds must be held out");
    }
  }
  opt.jobs = thread_count(opt.jobs);
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(opt.out);
  const PresetStore store(opt.presets_dir.empty() ? default_presets_dir() : opt.presets_dir);
  const DistribuCaption cap = distribu_caption(store);
  const Lengths len{opt.panel_cycles, opt.snapshot_cycles, opt.distribu_cycles};
  RunCache cache(opt, store);
  FidelityStudyResult res;

  // 1. Calibration.
  res.calibrations = calibrate(cache, opt);

  // 2. Validation: two models per calibrated family, and the null baseline.
  std::vector<StudyModel> models;
  for (const FamilyCalibration& c : res.calibrations) {
    if (!std::isfinite(c.fit.scale)) continue;
    for (bool conjecture : {false, true}) {
      StudyModel m;
      m.family = c.family;
      m.distribu_conjecture = conjecture;
      // The same half stroke for distribu in both readings (distribu_scale).
      m.scale = conjecture ? c.fit.scale * cap.printed / (kConjectureAmplitudeSigma * cap.sigma)
                           : c.fit.scale;
      if (m.scale <= 10.0) models.push_back(m);
    }
  }
  StudyModel null;
  null.null_baseline = true;
  models.push_back(null);
  for (const StudyModel& m : models) need_model(cache, m, cap, opt.validation_seeds, len, false);
  cache.run_pending();
  for (const StudyModel& m : models)
    res.validation.push_back(score_model(cache, store, m, cap, opt.validation_seeds, len));
  for (std::size_t i = 0; i < res.validation.size(); ++i)
    if (res.winner < 0 || better_model(res.validation[i], res.validation[res.winner]))
      res.winner = static_cast<int>(i);

  // 3. The sensitivity scan.
  std::vector<StudyModel> scan;
  for (const StudyFamily& f : opt.families) {
    for (bool conjecture : {false, true}) {
      for (double s : opt.scan_scales) {
        StudyModel m;
        m.family = f;
        m.distribu_conjecture = conjecture;
        m.scale = s;
        scan.push_back(m);
      }
    }
  }
  for (const StudyModel& m : scan) need_model(cache, m, cap, opt.scan_seeds, len, true);
  cache.run_pending();
  for (const StudyModel& m : scan)
    res.scan.push_back(score_model(cache, store, m, cap, opt.scan_seeds, len));

  res.fit_seeds.assign(cache.fit_seeds().begin(), cache.fit_seeds().end());
  for (std::uint64_t s : opt.validation_seeds) {
    if (cache.fit_seeds().count(s))
      throw std::logic_error("fidelity study: validation seed " + std::to_string(s) +
                             " was used by a calibration or scan run");
  }
  res.runs = cache.total();
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Files (the other ranks of an MPI job only ran points).
  if (!reproduce_writes_files()) return res;
  ojson j;
  ojson families = ojson::array();
  for (const StudyFamily& f : opt.families) families.push_back(family_name(f));
  j["options"] = {{"calibration_seeds", opt.calibration_seeds},
                  {"scan_seeds", opt.scan_seeds},
                  {"validation_seeds", opt.validation_seeds},
                  {"fit_seeds_used", res.fit_seeds},
                  {"calibration_cycles", opt.calibration_cycles},
                  {"panel_cycles", opt.panel_cycles},
                  {"snapshot_cycles", opt.snapshot_cycles},
                  {"distribu_cycles", opt.distribu_cycles},
                  {"families", families},
                  {"calibration_scales", opt.calibration_scales},
                  {"calibration_rounds", opt.calibration_rounds},
                  {"scan_scales", opt.scan_scales}};
  j["paper_vx_rms"] = kPaperSpeeds;
  ojson cals = ojson::array();
  for (const FamilyCalibration& c : res.calibrations) {
    ojson pts = ojson::array();
    for (const CalibrationPoint& p : c.points) {
      ojson v = ojson::array();
      for (double x : p.v) v.push_back(json_number<ojson>(x));
      pts.push_back({{"distribu_scale", p.scale}, {"vx_rms", v}});
    }
    ojson at = ojson::array();
    for (double x : c.at_fit.v) at.push_back(json_number<ojson>(x));
    cals.push_back({{"family", family_name(c.family)},
                    {"fitted_distribu_scale", json_number<ojson>(c.fit.scale)},
                    {"bracketed", c.fit.bracketed},
                    {"points_used", c.fit.points_used},
                    {"why", c.fit.why},
                    {"vx_rms_at_fit", at},
                    {"cost_at_fit", json_number<ojson>(c.cost)},
                    {"points", pts}});
  }
  j["calibration"] = cals;
  j["validation"] = ojson::array();
  for (const ScoredModel& m : res.validation) j["validation"].push_back(scored_json(m));
  j["winner"] = res.winner;
  j["scan"] = ojson::array();
  for (const ScoredModel& m : res.scan) j["scan"].push_back(scored_json(m));
  j["runs"] = res.runs;
  j["wall_seconds"] = res.wall_seconds;
  repro_write_text(opt.out / "fidelity_study.json", j.dump(1) + "\n");
  std::ostringstream csv;
  csv << "waveform,base_law,distribu_amplitude_sigma,scale,score,scored_items";
  for (int k = 1; k <= 12; ++k) csv << ",item" << k;
  csv << '\n';
  for (const ScoredModel& m : res.scan) {
    csv << to_string(m.model.family.waveform) << ',' << to_string(m.model.family.law) << ','
        << (m.model.distribu_conjecture ? kConjectureAmplitudeSigma : 0.8) << ',' << m.model.scale
        << ',' << m.score << ',' << m.scored;
    for (const ScoreItem& i : m.items) csv << ',' << (i.pass ? 1 : 0);
    csv << '\n';
  }
  repro_write_text(opt.out / "fidelity_scan.csv", csv.str());
  repro_write_text(opt.out / "fidelity_study.md", fidelity_study_markdown(res, opt));
  return res;
}

std::string fidelity_study_markdown(const FidelityStudyResult& res,
                                    const FidelityStudyOptions& opt) {
  std::ostringstream md;
  md << "# The fidelity study\n\n"
     << "Calibration seeds " << seed_list(opt.calibration_seeds) << " (distribu, "
     << significant(opt.calibration_cycles, 6) << " cycles each); validation seeds "
     << seed_list(opt.validation_seeds) << " (panels " << significant(opt.panel_cycles, 6)
     << " cycles, snapshot " << significant(opt.snapshot_cycles, 6) << ", distribu and its reference "
     << significant(opt.distribu_cycles, 6) << "); scan seeds " << seed_list(opt.scan_seeds)
     << ". Seeds any calibration or scan run used: " << seed_list(res.fit_seeds)
     << " (none of them a validation seed). " << res.runs << " runs in "
     << significant(res.wall_seconds, 4) << " s wall.\n\n";

  md << "## Calibration: drive.scale fitted to figpdv's four v_x^rms\n\n"
     << "distribu at its caption's A = 0.8 sigma; the scale d minimises the sum of the squared "
        "log ratios (core/analysis/calibration.h). A model reading distribu as 0.4 sigma runs at "
        "scale 2 d, the same half stroke. Residuals ln(v/v_paper) measured at the fitted scale.\n\n"
     << "| family | fitted d | ";
  for (const char* n : kSpeedNames) md << n << " | ";
  md << "cost | points |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const FamilyCalibration& c : res.calibrations) {
    md << "| " << family_name(c.family) << " | " << significant(c.fit.scale, 4)
       << (c.fit.bracketed || !std::isfinite(c.fit.scale) ? "" : " (at the ladder's end)") << " | ";
    for (int k = 0; k < 4; ++k) {
      const double v = c.at_fit.v[k];
      md << significant(v, 3) << " (" << (std::isfinite(v) ? significant(std::log(v / kPaperSpeeds[k]), 2) : "-")
         << ") | ";
    }
    md << significant(c.cost, 2) << " | " << c.points.size() << (c.fit.why.empty() ? "" : "; " + c.fit.why)
       << " |\n";
  }
  md << "\nPaper: " << kPaperSpeeds[0] << " / " << kPaperSpeeds[1] << " (full), " << kPaperSpeeds[2]
     << " / " << kPaperSpeeds[3] << " (empty) cm/s, light / heavy.\n\n";

  md << "## Validation on the held-out seeds\n\n";
  std::set<int> null_passes;
  for (const ScoredModel& m : res.validation)
    if (m.model.null_baseline)
      for (const ScoreItem& i : m.items)
        if (i.pass && i.scored) null_passes.insert(i.number);
  md << "| item | claim |";
  for (const ScoredModel& m : res.validation) md << " " << m.model.name() << " |";
  md << "\n| --- | --- |";
  for (std::size_t k = 0; k < res.validation.size(); ++k) md << " --- |";
  md << "\n| | drive.scale |";
  for (const ScoredModel& m : res.validation) md << " " << significant(m.model.scale, 4) << " |";
  md << "\n| | R_effective / R_caption |";
  for (const ScoredModel& m : res.validation) md << " " << significant(m.R_effective_factor, 3) << " |";
  if (!res.validation.empty()) {
    for (std::size_t k = 0; k < res.validation.front().items.size(); ++k) {
      const ScoreItem& first = res.validation.front().items[k];
      md << "\n| " << first.number << (null_passes.count(first.number) ? " (null passes)" : "")
         << " | " << first.claim << " |";
      for (const ScoredModel& m : res.validation) {
        const ScoreItem& i = m.items[k];
        md << " " << (!i.scored ? (i.pass ? "(yes)" : "(no)") : i.pass ? "yes" : "no") << " |";
      }
    }
  }
  md << "\n| | **score** |";
  for (const ScoredModel& m : res.validation) md << " **" << m.score << "** of " << m.scored << " |";
  md << "\n| | departures |";
  for (const ScoredModel& m : res.validation) md << " " << m.departures.size() << " |";
  md << "\n\nItems marked \"null passes\" are passed by the printed reading too, a hot symmetric "
        "gas: they do not tell the models apart. Item 9 (in brackets) is the calibration's "
        "target, not scored.\n\n";
  if (res.winner >= 0) {
    const ScoredModel& w = res.validation[res.winner];
    md << "**The default by the rule** (highest score, then fewer departures, then the triangle, "
          "then the calibration cost): "
       << w.model.name() << " at drive.scale " << significant(w.model.scale, 4) << ", " << w.score
       << " of " << w.scored << ".";
    if (w.departures.empty()) {
      md << " It follows the text.\n\n";
    } else {
      md << " Its departures from the text:\n\n";
      for (const std::string& d : w.departures) md << "- " << d << "\n";
      md << "\n";
    }
    md << "### Item by item, " << w.model.name() << "\n\n| item | claim | passes | measured |\n"
       << "| --- | --- | --- | --- |\n";
    for (const ScoreItem& i : w.items)
      md << "| " << i.number << " | " << i.claim << " | "
         << (!i.scored ? "not scored" : i.pass ? "yes" : "**no**") << " | " << i.measured << " |\n";
    md << "\n";
  }
  md << "### Departures of each model\n\n";
  for (const ScoredModel& m : res.validation) {
    md << "- " << m.model.name() << ": ";
    if (m.departures.empty()) md << "none";
    for (std::size_t k = 0; k < m.departures.size(); ++k) md << (k ? "; " : "") << m.departures[k];
    md << "\n";
  }
  md << "\n";
  if (!res.scan.empty()) {
    md << "## Sensitivity: the score against drive.scale (fitted to the scorecard)\n\n"
       << "Each model on the scan seeds " << seed_list(opt.scan_seeds)
       << " at every scale of the ladder. A model's best score here is fitted to the scorecard "
          "itself, so it is not a result; it shows how much the score depends on the one "
          "number the calibration fixes.\n\n"
       << "| model | best score (fitted to the scorecard) | at scales | calibrated scale |\n"
       << "| --- | --- | --- | --- |\n";
    std::map<std::string, std::vector<const ScoredModel*>> by;
    for (const ScoredModel& m : res.scan) by[m.model.name()].push_back(&m);
    for (const auto& [name, list] : by) {
      int best = -1;
      for (const ScoredModel* m : list) best = std::max(best, m->score);
      std::string at;
      for (const ScoredModel* m : list)
        if (m->score == best) at += (at.empty() ? "" : ", ") + significant(m->model.scale, 3);
      std::string cal = "-";
      for (const ScoredModel& v : res.validation)
        if (v.model.name() == name) cal = significant(v.model.scale, 4);
      md << "| " << name << " | " << best << " of " << list.front()->scored << " | " << at << " | "
         << cal << " |\n";
    }
    md << "\n| model | scale | score | items 1-12 (- not scored) |\n| --- | --- | --- | --- |\n";
    for (const ScoredModel& m : res.scan)
      md << "| " << m.model.name() << " | " << significant(m.model.scale, 3) << " | " << m.score
         << " | `" << pass_string(m) << "` |\n";
  }
  return md.str();
}

}  // namespace gran
