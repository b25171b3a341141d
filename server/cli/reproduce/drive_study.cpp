// gransim reproduce --figure drive-study: see server/cli/reproduce/drive_study.h.
#include "server/cli/reproduce/drive_study.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/util/format.h"
#include "core/util/parallel.h"
#include "core/analysis/recorded_run.h"
#include "core/analysis/residence.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/observables_json.h"
#include "server/io/presets.h"
#include "server/cli/reproduce/reproduce_sweep.h"

namespace gran {

namespace {

using ojson = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPaperLightFullRms = 38.29;  // figpdv, cm/s
// A normal run takes 150-300 events per cycle; a bed near collapse far more.
constexpr double kMaxEventsPerCycle = 20000.0;

const std::vector<std::string> kPanelPresets = {
    "panels4-A",      "panels4-B",      "panels4-C",      "panels4-D",
    "panels4-freq-A", "panels4-freq-B", "panels4-freq-C", "panels4-freq-D",
    "panels4dp-A",    "panels4dp-B",    "panels4dp-C",    "panels4dp-D",
    "snapshot"};

enum class RunKind { kPanel, kDistribu, kReference };

struct Family {
  Waveform waveform = Waveform::kTriangle;
  BaseLaw law = BaseLaw::kElastic;
};

std::string family_name(const Family& f) {
  return std::string(to_string(f.waveform)) + "/" + to_string(f.law);
}

struct RunSpec {
  std::string preset;  ///< for kDistribu and kReference: "distribu"
  RunKind kind = RunKind::kPanel;
  Family family;
  double scale = 1.0;
  std::uint64_t seed = 1;

  std::string key() const {
    const char* k = kind == RunKind::kPanel ? "panel" : kind == RunKind::kDistribu ? "distribu" : "reference";
    return preset + "/" + k + "/" + family_name(family) + "/" + shortest(scale) + "/" +
           std::to_string(seed);
  }
};

struct StudyRun {
  std::string error;
  bool features_ok = false;
  PanelFeatures features;
  std::string features_error;
  // distribu
  FullEmptyRecord full_empty;
  std::vector<ResidenceInterval> intervals;
  Histogram com;
  double barrier_height = 0.0, m1 = 0.0, m2 = 0.0, r = 0.0;
  // reference
  Profiles profiles;
  double wall = 0.0, cycles = 0.0;
  std::uint64_t events = 0;
};

// A StudyRun as its point file keeps it (server/cli/reproduce/reproduce_sweep.h):
// every field the scorecards read, doubles exact (NaN as null).
double number_at(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = j.at(key);
  return v.is_null() ? kNaN : v.get<double>();
}

nlohmann::json study_run_json(const StudyRun& r) {
  const PanelFeatures& f = r.features;
  nlohmann::json j{{"error", r.error},
          {"features_ok", r.features_ok},
          {"features",
           {{"samples", f.samples},
            {"mean", json_number<nlohmann::json>(f.mean)},
            {"decided", json_number<nlohmann::json>(f.decided)},
            {"switches", f.switches},
            {"lead",
             {{"switches", f.lead.switches},
              {"light_first", f.lead.light_first},
              {"median_lead", json_number<nlohmann::json>(f.lead.median_lead)}}},
            {"regime_ok", f.regime_ok},
            {"regime", static_cast<int>(f.regime)}}},
          {"features_error", r.features_error}};
  const FullEmptyRecord& fe = r.full_empty;
  nlohmann::json vx = nlohmann::json::array();
  for (const auto& side : fe.vx)
    for (const Histogram& h : side) vx.push_back(histogram_json(h));
  nlohmann::json windows = nlohmann::json::array();
  for (const FullCompartmentSample& w : fe.windows)
    windows.push_back({w.light, w.T1, w.T2, w.M11, w.M12, w.M22, w.duration});
  j["full_empty"] = {{"vx", vx},
                     {"z", fe.z},
                     {"density_sum", fe.density_sum},
                     {"energy_sum", fe.energy_sum},
                     {"looks_full", fe.looks_full},
                     {"windows", windows},
                     {"windows_full", fe.windows_full},
                     {"windows_split", fe.windows_split}};
  nlohmann::json intervals = nlohmann::json::array();
  for (const ResidenceInterval& i : r.intervals)
    intervals.push_back({i.start, i.end, static_cast<int>(i.side), i.censored_start, i.censored_end});
  j["intervals"] = intervals;
  j["com"] = histogram_json(r.com);
  j["barrier_height"] = r.barrier_height;
  j["m1"] = r.m1;
  j["m2"] = r.m2;
  j["r"] = r.r;
  j["profiles"] = profiles_json(r.profiles);
  j["wall"] = r.wall;
  j["cycles"] = r.cycles;
  j["events"] = r.events;
  return j;
}

StudyRun study_run_from_json(const nlohmann::json& j) {
  StudyRun r;
  r.error = j.at("error").get<std::string>();
  r.features_ok = j.at("features_ok").get<bool>();
  const nlohmann::json& f = j.at("features");
  r.features.samples = f.at("samples").get<std::size_t>();
  r.features.mean = number_at(f, "mean");
  r.features.decided = number_at(f, "decided");
  r.features.switches = f.at("switches").get<int>();
  const nlohmann::json& lead = f.at("lead");
  r.features.lead.switches = lead.at("switches").get<int>();
  r.features.lead.light_first = lead.at("light_first").get<int>();
  r.features.lead.median_lead = number_at(lead, "median_lead");
  r.features.regime_ok = f.at("regime_ok").get<bool>();
  r.features.regime = static_cast<RegimeLabel>(f.at("regime").get<int>());
  r.features_error = j.at("features_error").get<std::string>();
  const nlohmann::json& fe = j.at("full_empty");
  const nlohmann::json& vx = fe.at("vx");
  for (int side = 0; side < 2; ++side)
    for (int mu = 0; mu < 2; ++mu) r.full_empty.vx[side][mu] = histogram_from_json(vx.at(2 * side + mu));
  r.full_empty.z = fe.at("z").get<std::vector<double>>();
  r.full_empty.density_sum = fe.at("density_sum").get<std::vector<std::vector<double>>>();
  r.full_empty.energy_sum = fe.at("energy_sum").get<std::vector<std::vector<double>>>();
  r.full_empty.looks_full = fe.at("looks_full").get<double>();
  for (const nlohmann::json& w : fe.at("windows")) {
    FullCompartmentSample s;
    s.light = w.at(0).get<int>();
    s.T1 = w.at(1).get<double>();
    s.T2 = w.at(2).get<double>();
    s.M11 = w.at(3).get<double>();
    s.M12 = w.at(4).get<double>();
    s.M22 = w.at(5).get<double>();
    s.duration = w.at(6).get<double>();
    r.full_empty.windows.push_back(s);
  }
  r.full_empty.windows_full = fe.at("windows_full").get<int>();
  r.full_empty.windows_split = fe.at("windows_split").get<int>();
  for (const nlohmann::json& i : j.at("intervals")) {
    ResidenceInterval v;
    v.start = i.at(0).get<double>();
    v.end = i.at(1).get<double>();
    v.side = static_cast<Side>(i.at(2).get<int>());
    v.censored_start = i.at(3).get<bool>();
    v.censored_end = i.at(4).get<bool>();
    r.intervals.push_back(v);
  }
  r.com = histogram_from_json(j.at("com"));
  r.barrier_height = j.at("barrier_height").get<double>();
  r.m1 = j.at("m1").get<double>();
  r.m2 = j.at("m2").get<double>();
  r.r = j.at("r").get<double>();
  r.profiles = profiles_from_json(j.at("profiles"));
  r.wall = j.at("wall").get<double>();
  r.cycles = j.at("cycles").get<double>();
  r.events = j.at("events").get<std::uint64_t>();
  return r;
}

class RunCache {
 public:
  RunCache(const DriveStudyOptions& opt, const PresetStore& store) : opt_(opt), store_(store) {}

  void need(const RunSpec& s) {
    const std::string k = s.key();
    if (runs_.count(k) || queued_.count(k)) return;
    queued_.insert(k);
    pending_.push_back(s);
  }

  /// Runs what need() queued, longest first, on opt.jobs threads (or over
  /// the ranks of an MPI job): batch K is a sweep in
  /// OUT/drive_study_runs/batch-KK, so a killed study resumes there.
  void run_pending() {
    std::vector<RunSpec> todo;
    todo.swap(pending_);
    queued_.clear();
    std::stable_sort(todo.begin(), todo.end(), [](const RunSpec& a, const RunSpec& b) {
      return (a.kind == RunKind::kDistribu) > (b.kind == RunKind::kDistribu);
    });
    ++batches_;
    if (todo.empty()) return;
    std::vector<nlohmann::json> docs;
    std::vector<std::string> keys;
    for (const RunSpec& r : todo) {
      docs.push_back(doc_of(r));
      keys.push_back(r.key());
    }
    SweepSpec spec;
    spec.base = docs;  // the batch's configs identify it, with the run lengths
    spec.length.cycles = opt_.panel_cycles;
    spec.analysis = "gransim reproduce drive-study 1: record_run of each run (panels " +
                    shortest(opt_.panel_cycles) + " cycles, distribu and its reference " +
                    shortest(opt_.distribu_cycles) + "), its scorecard features, full/empty "
                    "record, residence intervals and profiles";
    const DriveStudyOptions opt = opt_;
    spec.runner = [todo, opt](const SweepPoint& point, std::ostream& out) {
      const StudyRun run = execute(todo[point.id], point.doc, opt);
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
    const SweepFiles got = run_reproduce_sweep(spec, points, opt_.out / "drive_study_runs" / name,
                                               opt_.jobs, opt_.progress);
    for (std::size_t k = 0; k < todo.size(); ++k) {
      auto run = std::make_shared<StudyRun>();
      if (got.files[k].is_object()) {
        try {
          *run = study_run_from_json(got.files[k]);
        } catch (const nlohmann::json::exception& e) {
          run->error = points[k].file + ": not a drive-study run (" + e.what() + ")";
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
    if (it == runs_.end()) throw std::logic_error("drive study: run not done: " + s.key());
    return *it->second;
  }

  int total() const { return total_; }

 private:
  nlohmann::json doc_of(const RunSpec& s) const {
    nlohmann::json doc = store_.load(s.preset);
    doc["seed"] = s.seed;
    doc["drive"]["scale"] = s.scale;
    doc["drive"]["waveform"] = to_string(s.family.waveform);
    doc["restitution"]["base_law"] = to_string(s.family.law);
    if (s.kind == RunKind::kReference) {
      doc["compartments"] = 1;
      doc["box"]["width"] = doc["box"]["width"].get<double>() / 2.0;
    }
    return doc;
  }

  static StudyRun execute(const RunSpec& s, const nlohmann::json& doc, const DriveStudyOptions& opt_) {
    StudyRun out;
    try {
      const SimConfig cfg = sim_config_from_json(doc);
      RecordOptions ro;
      ro.max_events_per_cycle = kMaxEventsPerCycle;
      ro.cycles = s.kind == RunKind::kDistribu ? opt_.distribu_cycles : opt_.panel_cycles;
      if (s.kind == RunKind::kDistribu) {
        ro.full_empty = true;
        ro.discard_cycles = std::min(1000.0, 0.05 * ro.cycles);
      }
      RecordedRun run = record_run(cfg, ro);
      out.error = run.error;
      out.wall = run.wall_seconds;
      out.cycles = run.cycles;
      out.events = run.events;
      if (s.kind == RunKind::kReference) {
        out.profiles = run.observables.profiles;
        return out;
      }
      try {
        out.features = panel_features(run.series, s.kind == RunKind::kDistribu ? 0.05 : 0.25);
        out.features_ok = true;
      } catch (const std::exception& e) {
        out.features_error = e.what();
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

  const DriveStudyOptions& opt_;
  const PresetStore& store_;
  std::map<std::string, std::shared_ptr<StudyRun>> runs_;
  std::set<std::string> queued_;
  std::vector<RunSpec> pending_;
  int total_ = 0;
  int batches_ = 0;
};

// The runs one scorecard needs: panels at `scale`, distribu and its
// reference at `scale` (printed) or scale/2 (the erratum reading).
void need_scorecard(RunCache& cache, const Family& fam, double scale, bool erratum,
                    const std::vector<std::uint64_t>& seeds) {
  const double ds = erratum ? scale / 2.0 : scale;
  for (std::uint64_t seed : seeds) {
    for (const std::string& p : kPanelPresets) cache.need({p, RunKind::kPanel, fam, scale, seed});
    cache.need({"distribu", RunKind::kDistribu, fam, ds, seed});
    cache.need({"distribu", RunKind::kReference, fam, ds, seed});
  }
}

DriveCandidate score_candidate(const RunCache& cache, const std::string& name, const Family& fam,
                               double scale, bool erratum, int fitted,
                               const std::vector<std::uint64_t>& seeds) {
  DriveCandidate c;
  c.name = name;
  c.waveform = fam.waveform;
  c.law = fam.law;
  c.scale = scale;
  c.distribu_erratum = erratum;
  c.changed_numbers = fitted + (erratum ? 1 : 0);
  c.seeds = seeds;
  ScorecardInput in;
  for (const std::string& p : kPanelPresets) {
    std::vector<PanelFeatures>& list = in.panels[p];
    for (std::uint64_t seed : seeds) {
      const StudyRun& r = cache.get({p, RunKind::kPanel, fam, scale, seed});
      // A run that failed (stall, event budget) is kept only if it has
      // features; the claim then rests on what it showed before failing.
      if (r.features_ok) list.push_back(r.features);
    }
    if (list.empty()) in.panels.erase(p);
  }
  const double ds = erratum ? scale / 2.0 : scale;
  std::vector<DistribuRunParts> parts;
  std::vector<const Profiles*> refs;
  double h = 0.0, m1 = 0.0, m2 = 0.0, r = 0.0;
  for (std::uint64_t seed : seeds) {
    const StudyRun& d = cache.get({"distribu", RunKind::kDistribu, fam, ds, seed});
    const StudyRun& ref = cache.get({"distribu", RunKind::kReference, fam, ds, seed});
    if (!d.error.empty() && d.full_empty.windows_full == 0) continue;
    parts.push_back({&d.full_empty, &d.intervals, &d.com});
    h = d.barrier_height, m1 = d.m1, m2 = d.m2, r = d.r;
    if (ref.error.empty()) refs.push_back(&ref.profiles);
  }
  pool_distribu(in, parts, refs, h, m1, m2, r);
  c.light_full_vx_rms = in.velocities.side[kFull][0].v_rms;
  c.items = score(in);
  c.score = score_total(c.items);
  return c;
}

// The light full-compartment v_x^rms of distribu at `scale`, pooled over seeds
// (the only number fit (a) needs), in a candidate without panels.
DriveCandidate score_candidate_distribu(const RunCache& cache, const Family& fam, double scale,
                                        const std::vector<std::uint64_t>& seeds) {
  FullEmptyRecord pooled;
  for (std::uint64_t seed : seeds) {
    pooled.merge(cache.get({"distribu", RunKind::kDistribu, fam, scale, seed}).full_empty);
  }
  DriveCandidate c;
  c.waveform = fam.waveform;
  c.law = fam.law;
  c.scale = scale;
  c.light_full_vx_rms = velocity_measures(pooled).side[kFull][0].v_rms;
  return c;
}

// Log-log interpolation of the scale at which v(scale) = target, between the
// first pair of neighbouring scan scales that brackets it; NaN if none does.
double fit_scale(const std::vector<std::pair<double, double>>& scale_v, double target) {
  for (std::size_t i = 1; i < scale_v.size(); ++i) {
    const auto [s0, v0] = scale_v[i - 1];
    const auto [s1, v1] = scale_v[i];
    if (!(v0 > 0.0) || !(v1 > 0.0)) continue;
    if ((v0 - target) * (v1 - target) > 0.0) continue;
    if (v0 == v1) return s0;
    const double a = (std::log(target) - std::log(v0)) / (std::log(v1) - std::log(v0));
    return std::exp(std::log(s0) + a * (std::log(s1) - std::log(s0)));
  }
  return kNaN;
}

// The scan scale with the best score: ties go to the (lower) middle of the
// longest run of consecutive best-scoring scales.
double best_scale(const std::vector<const DriveCandidate*>& scan) {
  int best = -1;
  for (const DriveCandidate* c : scan) best = std::max(best, c->score);
  std::size_t run_start = 0, run_len = 0, best_start = 0, best_len = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan[i]->score == best) {
      if (run_len == 0) run_start = i;
      ++run_len;
      if (run_len > best_len) best_len = run_len, best_start = run_start;
    } else {
      run_len = 0;
    }
  }
  if (best_len == 0) return kNaN;
  return scan[best_start + (best_len - 1) / 2]->scale;
}

// The choice: a better candidate has the higher score, then fewer changed
// numbers, then a scale closer to 1 (on a log scale).
bool better(const DriveCandidate& a, const DriveCandidate& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.changed_numbers != b.changed_numbers) return a.changed_numbers < b.changed_numbers;
  return std::fabs(std::log(a.scale)) < std::fabs(std::log(b.scale));
}

ojson candidate_json(const DriveCandidate& c) {
  ojson items = ojson::array();
  for (const ScoreItem& i : c.items) {
    items.push_back({{"item", i.number}, {"claim", i.claim}, {"pass", i.pass}, {"measured", i.measured}});
  }
  return {{"name", c.name},
          {"waveform", to_string(c.waveform)},
          {"base_law", to_string(c.law)},
          {"scale", c.scale},
          {"distribu_amplitude_sigma", c.distribu_erratum ? 0.4 : 0.8},
          {"changed_numbers", c.changed_numbers},
          {"seeds", c.seeds},
          {"score", c.score},
          {"light_full_vx_rms", json_number<ojson>(c.light_full_vx_rms)},
          {"items", items}};
}

std::string reading(const DriveCandidate& c) {
  return c.distribu_erratum ? "0.4 (erratum)" : "0.8 (printed)";
}

std::string pass_string(const DriveCandidate& c) {
  std::string s;
  for (const ScoreItem& i : c.items) s += i.pass ? 'Y' : '.';
  return s;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path.string() + " for writing");
  f << text;
  if (!f) throw std::runtime_error("writing " + path.string() + " failed");
}

}  // namespace

namespace {

Waveform waveform_named(const std::string& name) {
  if (name == "triangle") return Waveform::kTriangle;
  if (name == "sawtooth") return Waveform::kSawtooth;
  if (name == "sine") return Waveform::kSine;
  throw std::invalid_argument("merge: waveform \"" + name + "\"");
}

BaseLaw base_law_named(const std::string& name) {
  if (name == "elastic") return BaseLaw::kElastic;
  if (name == "velocity_dependent") return BaseLaw::kVelocityDependent;
  if (name == "constant") return BaseLaw::kConstant;
  throw std::invalid_argument("merge: base law \"" + name + "\"");
}

DriveCandidate candidate_from_json(const nlohmann::json& j) {
  DriveCandidate c;
  c.name = j.at("name").get<std::string>();
  c.waveform = waveform_named(j.value("waveform", std::string("triangle")));
  c.law = base_law_named(j.at("base_law").get<std::string>());
  c.scale = j.at("scale").get<double>();
  c.distribu_erratum = j.at("distribu_amplitude_sigma").get<double>() < 0.6;
  c.changed_numbers = j.at("changed_numbers").get<int>();
  c.seeds = j.at("seeds").get<std::vector<std::uint64_t>>();
  c.score = j.at("score").get<int>();
  c.light_full_vx_rms = j["light_full_vx_rms"].is_number() ? j["light_full_vx_rms"].get<double>() : kNaN;
  for (const nlohmann::json& i : j.at("items")) {
    c.items.push_back({i.at("item").get<int>(), i.at("claim").get<std::string>(),
                       i.at("pass").get<bool>(), i.at("measured").get<std::string>()});
  }
  return c;
}

}  // namespace

DriveStudyResult run_drive_study(const DriveStudyOptions& in) {
  DriveStudyOptions opt = in;
  if (opt.out.empty()) throw std::invalid_argument("--out: an output directory is required");
  if (!(opt.panel_cycles >= 1000.0) || !(opt.distribu_cycles >= 1000.0)) {
    throw std::invalid_argument("drive study: run lengths must be at least 1000 cycles");
  }
  if (opt.seeds.empty()) throw std::invalid_argument("drive study: no seeds");
  if (opt.families.empty()) throw std::invalid_argument("drive study: no family to scan");
  for (StudyFamily& f : opt.families) {
    if (f.scales.empty()) throw std::invalid_argument("drive study: a family without scales");
    for (double s : f.scales) {
      if (!(s > 0.0 && s <= 10.0)) {
        throw std::invalid_argument("drive study: scale " + shortest(s) + " outside (0, 10]");
      }
    }
    std::sort(f.scales.begin(), f.scales.end());
  }
  opt.jobs = thread_count(opt.jobs);
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(opt.out);
  const PresetStore store(opt.presets_dir.empty() ? default_presets_dir() : opt.presets_dir);
  RunCache cache(opt, store);
  DriveStudyResult res;

  // 1. The scan: every family and scale, both readings of distribu.
  for (const StudyFamily& f : opt.families) {
    for (double s : f.scales) {
      need_scorecard(cache, {f.waveform, f.law}, s, false, opt.seeds);
      need_scorecard(cache, {f.waveform, f.law}, s, true, opt.seeds);
    }
  }
  cache.run_pending();
  for (const StudyFamily& f : opt.families) {
    for (bool erratum : {false, true}) {
      for (double s : f.scales) {
        res.scan.push_back(
            score_candidate(cache, "scan", {f.waveform, f.law}, s, erratum, 1, opt.seeds));
      }
    }
  }

  // 2. The fits, then the candidates.
  struct Want {
    std::string name;
    Family family;
    double scale;
    bool erratum;
    int fitted;
  };
  std::vector<Want> wants;
  for (const StudyFamily& f : opt.families) {
    const Family fam{f.waveform, f.law};
    std::vector<std::pair<double, double>> v;
    std::vector<const DriveCandidate*> scan_p, scan_e;
    for (const DriveCandidate& c : res.scan) {
      if (c.law != f.law || c.waveform != f.waveform) continue;
      (c.distribu_erratum ? scan_e : scan_p).push_back(&c);
      if (!c.distribu_erratum) v.push_back({c.scale, c.light_full_vx_rms});
    }
    // distribu alone at scale s: its pooled light full-compartment v_x^rms.
    auto probe = [&](double s_new) {
      for (std::uint64_t seed : opt.seeds) {
        cache.need({"distribu", RunKind::kDistribu, fam, s_new, seed});
        cache.need({"distribu", RunKind::kReference, fam, s_new, seed});
      }
      cache.run_pending();
      v.push_back({s_new, score_candidate_distribu(cache, fam, s_new, opt.seeds).light_full_vx_rms});
      std::sort(v.begin(), v.end());
    };
    double sa = fit_scale(v, kPaperLightFullRms);
    // Not bracketed by the scan: extrapolate from its nearer end on a log-log
    // line through its two end points and run distribu there, until bracketed.
    for (int step = 0; step < 4 && !std::isfinite(sa) && v.size() >= 2; ++step) {
      std::sort(v.begin(), v.end());
      const bool above = v.front().second > kPaperLightFullRms;  // even the lowest scale is too hot
      const auto [s0, v0] = above ? v[0] : v[v.size() - 2];
      const auto [s1, v1] = above ? v[1] : v[v.size() - 1];
      if (!(v0 > 0.0) || !(v1 > 0.0)) break;
      double slope = std::log(v1 / v0) / std::log(s1 / s0);
      slope = std::clamp(std::isfinite(slope) ? slope : 1.0, 0.3, 3.0);
      const auto [se, ve] = above ? v.front() : v.back();
      const double s_new = se * std::pow(kPaperLightFullRms / ve, 1.0 / slope);
      if (!(s_new > 0.01 && s_new <= 10.0)) break;
      probe(s_new);
      sa = fit_scale(v, kPaperLightFullRms);
    }
    // v(s) is not a power law where the bed starts to cluster: run the
    // interpolated scale and interpolate again until within 2 %.
    for (int step = 0; step < 4 && std::isfinite(sa); ++step) {
      const auto hit = std::find_if(v.begin(), v.end(), [&](const auto& p) { return p.first == sa; });
      if (hit == v.end()) probe(sa);
      const auto at = std::find_if(v.begin(), v.end(), [&](const auto& p) { return p.first == sa; });
      if (std::fabs(at->second / kPaperLightFullRms - 1.0) <= 0.02) break;
      sa = fit_scale(v, kPaperLightFullRms);
    }
    res.fit_a.push_back(sa);
    res.fit_a_points.push_back(v);
    for (bool erratum : {false, true}) {
      wants.push_back({"printed", fam, 1.0, erratum, 0});
      wants.push_back({"whole-stroke", fam, 0.5, erratum, 0});
      // distribu at A = 0.4 sigma and scale 2 s_a is the printed distribu at s_a.
      const double fa = erratum ? 2.0 * sa : sa;
      if (std::isfinite(fa) && fa > 0.0 && fa <= 10.0) wants.push_back({"fit-a", fam, fa, erratum, 1});
      const double fb = best_scale(erratum ? scan_e : scan_p);
      if (std::isfinite(fb)) wants.push_back({"fit-b", fam, fb, erratum, 1});
    }
  }
  for (const Want& w : wants) need_scorecard(cache, w.family, w.scale, w.erratum, opt.seeds);
  cache.run_pending();
  for (const Want& w : wants) {
    res.candidates.push_back(
        score_candidate(cache, w.name, w.family, w.scale, w.erratum, w.fitted, opt.seeds));
  }
  // An earlier study of other families joins the choice (not re-run).
  if (!opt.merge.empty()) {
    const nlohmann::json old = read_json_file(opt.merge);
    for (const char* part : {"scan", "candidates"}) {
      for (const nlohmann::json& j : old.at(part)) {
        DriveCandidate c = candidate_from_json(j);
        const bool rerun = std::any_of(opt.families.begin(), opt.families.end(), [&](const StudyFamily& f) {
          return f.waveform == c.waveform && f.law == c.law;
        });
        if (rerun) continue;
        (std::string(part) == "scan" ? res.scan : res.candidates).push_back(c);
      }
    }
  }
  for (std::size_t i = 0; i < res.candidates.size(); ++i) {
    if (res.winner < 0 || better(res.candidates[i], res.candidates[res.winner])) {
      res.winner = static_cast<int>(i);
    }
  }

  // 3. The winner on seeds it was not chosen on.
  if (res.winner >= 0 && !opt.validation_seeds.empty()) {
    const DriveCandidate& w = res.candidates[res.winner];
    const Family fam{w.waveform, w.law};
    need_scorecard(cache, fam, w.scale, w.distribu_erratum, opt.validation_seeds);
    cache.run_pending();
    res.validation = score_candidate(cache, w.name + " (validation seeds)", fam, w.scale,
                                     w.distribu_erratum, w.changed_numbers - (w.distribu_erratum ? 1 : 0),
                                     opt.validation_seeds);
  }
  res.runs = cache.total();
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Files (the other ranks of an MPI job only ran points).
  if (!reproduce_writes_files()) return res;
  ojson j;
  ojson families = ojson::array();
  for (const StudyFamily& f : opt.families) {
    families.push_back({{"waveform", to_string(f.waveform)}, {"base_law", to_string(f.law)}, {"scales", f.scales}});
  }
  j["options"] = {{"panel_cycles", opt.panel_cycles},
                  {"distribu_cycles", opt.distribu_cycles},
                  {"seeds", opt.seeds},
                  {"validation_seeds", opt.validation_seeds},
                  {"families", families},
                  {"merged", opt.merge.empty() ? ojson() : ojson(opt.merge.string())}};
  ojson fits = ojson::object(), points = ojson::object();
  for (std::size_t i = 0; i < opt.families.size() && i < res.fit_a.size(); ++i) {
    const std::string name = family_name({opt.families[i].waveform, opt.families[i].law});
    fits[name] = json_number<ojson>(res.fit_a[i]);
    ojson list = ojson::array();
    for (const auto& [sc, v] : res.fit_a_points[i]) {
      list.push_back({{"scale", sc}, {"light_full_vx_rms", json_number<ojson>(v)}});
    }
    points[name] = list;
  }
  j["fit_a_scale"] = fits;
  j["fit_a_points"] = points;
  j["scan"] = ojson::array();
  for (const DriveCandidate& c : res.scan) j["scan"].push_back(candidate_json(c));
  j["candidates"] = ojson::array();
  for (const DriveCandidate& c : res.candidates) j["candidates"].push_back(candidate_json(c));
  j["winner"] = res.winner;
  if (res.winner >= 0 && !opt.validation_seeds.empty()) j["validation"] = candidate_json(res.validation);
  j["runs"] = res.runs;
  j["wall_seconds"] = res.wall_seconds;
  write_text(opt.out / "drive_study.json", j.dump(1) + "\n");
  std::ostringstream csv;
  csv << "waveform,base_law,scale,distribu_amplitude_sigma,score,light_full_vx_rms";
  for (int k = 1; k <= 12; ++k) csv << ",item" << k;
  csv << '\n';
  for (const DriveCandidate& c : res.scan) {
    csv << to_string(c.waveform) << ',' << to_string(c.law) << ',' << c.scale << ','
        << (c.distribu_erratum ? 0.4 : 0.8) << ',' << c.score << ',';
    if (std::isfinite(c.light_full_vx_rms)) csv << c.light_full_vx_rms;
    for (const ScoreItem& i : c.items) csv << ',' << (i.pass ? 1 : 0);
    csv << '\n';
  }
  write_text(opt.out / "drive_study_scan.csv", csv.str());
  write_text(opt.out / "drive_study.md", drive_study_markdown(res, opt));
  return res;
}

std::string drive_study_markdown(const DriveStudyResult& res, const DriveStudyOptions& opt) {
  std::ostringstream md;
  std::string seeds, vseeds;
  for (std::uint64_t s : opt.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
  for (std::uint64_t s : opt.validation_seeds) vseeds += (vseeds.empty() ? "" : ", ") + std::to_string(s);
  md << "# The drive study\n\n";
  md << "Scorecard of core/analysis/scorecard.h on seeds " << seeds << "; panels, snapshot and reference "
     << significant(opt.panel_cycles, 6) << " cycles, distribu " << significant(opt.distribu_cycles, 6)
     << " cycles per seed; " << res.runs << " runs in " << significant(res.wall_seconds, 4)
     << " s wall. Items: 1 panels4 A,B symmetric; 2 C switching, light first; 3 D localized; "
        "4 panels4-freq broken, C switching; 5 panels4dp no clean oscillation; 6 snapshot "
        "clustered; 7 distribu plateaus and double-peaked centre of mass; 8 residence ~6e3 T, "
        "exponential; 9 v_x^rms; 10 fit triples; 11 profiles; 12 dK1.\n\n";
  md << "## Candidates\n\n| candidate | waveform | base law | scale | distribu A / sigma | changed "
        "numbers | score | items 1-12 | light v_x^rms full (cm/s) |\n| --- | --- | --- | --- | --- | --- "
        "| --- | --- | --- |\n";
  for (std::size_t i = 0; i < res.candidates.size(); ++i) {
    const DriveCandidate& c = res.candidates[i];
    md << "| " << (static_cast<int>(i) == res.winner ? "**" + c.name + "** (chosen)" : c.name)
       << " | " << to_string(c.waveform) << " | " << to_string(c.law) << " | " << significant(c.scale, 4)
       << " | " << reading(c) << " | "
       << c.changed_numbers << " | " << c.score << " | `" << pass_string(c) << "` | "
       << significant(c.light_full_vx_rms) << " |\n";
  }
  md << "\nFit (a), the scale at which distribu's light v_x^rms in the full compartment is "
        "38.29 cm/s: ";
  for (std::size_t i = 0; i < opt.families.size() && i < res.fit_a.size(); ++i) {
    md << (i ? "; " : "") << family_name({opt.families[i].waveform, opt.families[i].law}) << " "
       << significant(res.fit_a[i], 4) << " (from";
    for (const auto& [sc, v] : res.fit_a_points[i]) md << " " << significant(sc, 4) << ": " << significant(v, 3);
    md << " cm/s)";
  }
  md << ".\n\n";
  if (res.winner >= 0) {
    const DriveCandidate& w = res.candidates[res.winner];
    md << "## The chosen drive, item by item\n\n" << w.name << ": waveform "
       << to_string(w.waveform) << ", base law " << to_string(w.law)
       << ", scale " << significant(w.scale, 4) << ", distribu A = " << reading(w) << ", score " << w.score
       << "/12 on seeds " << seeds;
    if (!opt.validation_seeds.empty())
      md << "; " << res.validation.score << "/12 on the validation seeds " << vseeds;
    md << ".\n\n| item | claim | seeds " << seeds << " | measured | validation seeds | measured |\n"
       << "| --- | --- | --- | --- | --- | --- |\n";
    for (std::size_t k = 0; k < w.items.size(); ++k) {
      const ScoreItem& i = w.items[k];
      md << "| " << i.number << " | " << i.claim << " | " << (i.pass ? "yes" : "**no**") << " | "
         << i.measured << " | ";
      if (k < res.validation.items.size()) {
        const ScoreItem& v = res.validation.items[k];
        md << (v.pass ? "yes" : "**no**") << " | " << v.measured;
      } else {
        md << " | ";
      }
      md << " |\n";
    }
    md << "\n";
  }
  md << "## The scan\n\n| waveform | base law | distribu A / sigma | scale | score | items 1-12 | "
        "light v_x^rms full (cm/s) |\n| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const DriveCandidate& c : res.scan) {
    md << "| " << to_string(c.waveform) << " | " << to_string(c.law) << " | " << reading(c) << " | "
       << significant(c.scale, 4) << " | "
       << c.score << " | `" << pass_string(c) << "` | " << significant(c.light_full_vx_rms) << " |\n";
  }
  return md.str();
}

}  // namespace gran
