#include "server/sessions/sweep_jobs.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include "core/util/parallel.h"
#include "core/util/format.h"
#include "core/util/task.h"
#include "server/io/errors.h"
#include "server/io/json_path.h"
#include "server/io/json_reader.h"
#include "server/io/presets.h"
#include "server/io/usage_error.h"
#include "server/sessions/disk_limit.h"
#include "server/sweep/sweep_plan.h"

namespace gran {

using nlohmann::json;

struct SweepJobs::Job : JobBase {
  SweepSpec spec;
  std::vector<SweepPoint> points;
  std::vector<SweepEntry> entries;  // under the table's lock
  std::size_t done = 0, failed = 0;
  TaskControl control;
  int jobs = 1;  ///< threads running its points

  void request_cancel() { control.cancelled = true; }  // the running point stops at its next chunk
  void save_fields(nlohmann::ordered_json& doc) const;
};

namespace {

DomainError bad(const std::string& field, const std::string& message) {
  return DomainError(ErrorKind::kBadInput, field + ": " + message, field);
}

/// A UsageError of the sweep code ("--axis KEY: ...") as the body names it.
DomainError bad_axes(const UsageError& e) {
  std::string m = e.message;
  if (m.rfind("--axis", 0) == 0) m.replace(0, 6, "axes");
  if (m.rfind("axes", 0) != 0) m = "axes: " + m;
  return DomainError(ErrorKind::kBadInput, m, "axes");
}

/// The body's base document: a preset or a whole config (what gransim sweep
/// reads from --preset or --config), with "set" applied as --set does.
json base_document(const PresetStore& presets, ObjectReader& in, std::string& preset) {
  in.string("preset", preset);
  const json* config = in.get("config");
  if (preset.empty() == (config == nullptr))
    throw bad("preset", "give exactly one of \"preset\" (a name, GET /api/presets) and \"config\" "
                        "(a whole EDMD config object)");
  json doc;
  if (!preset.empty()) {
    if (!presets.contains(preset))
      throw bad("preset", "\"" + preset + "\": no such preset; GET /api/presets lists them");
    doc = presets.load(preset);
  } else {
    if (!config->is_object()) throw bad("config", "expected an object (a whole EDMD config)");
    doc = *config;
  }
  if (doc.contains("model") && doc["model"] != "edmd")
    throw bad(preset.empty() ? "config.model" : "preset",
              "got model " + show_json(doc["model"]) +
                  ": a sweep runs the EDMD model (phase diagrams: POST /api/phase-diagrams)");
  if (const json* set = in.get("set")) {
    try {
      if (set->is_object()) {
        for (const auto& [k, v] : set->items()) set_at_path(doc, k, v);
      } else if (set->is_array()) {
        for (const json& s : *set) {
          if (!s.is_string()) throw bad("set", "expected \"key.path=value\" strings, got " + show_json(s));
          apply_assignment(doc, s.get<std::string>());
        }
      } else {
        throw bad("set", "expected an object {\"key.path\": value} or [\"key.path=value\", ...]");
      }
    } catch (const DomainError&) {
      throw;
    } catch (const UsageError& e) {
      throw bad("set", e.message);
    } catch (const std::exception& e) {
      throw bad("set", e.what());
    }
  }
  return doc;
}

// The axes of a body, each bounded before it is expanded by the points the
// sweep may still have (max_points over the product of the axes before it).
std::vector<ParamAxis> body_axes(ObjectReader& in, std::size_t max_points) {
  const json* axes = in.get("axes");
  if (axes == nullptr || !axes->is_array() || axes->empty())
    throw bad("axes", "expected a non-empty array of \"key=v1,v2,...\" or \"key=lo:hi:n[:log]\" "
                      "strings (gransim sweep --axis) or {\"key\": ..., \"values\": [...]}");
  std::vector<ParamAxis> out;
  std::size_t points = 1;
  for (std::size_t i = 0; i < axes->size(); ++i) {
    const json& a = (*axes)[i];
    const std::string field = "axes[" + std::to_string(i) + "]";
    const std::size_t room = max_points / points;
    if (a.is_string()) {
      try {
        out.push_back(parse_axis(a.get<std::string>(), room));
      } catch (const UsageError& e) {
        std::string m = e.message;
        if (m.rfind("--axis ", 0) == 0) m.erase(0, 7);
        if (m.find("points the sweep may still have") != std::string::npos)
          m += " (at most " + std::to_string(max_points) + " points per sweep on the server)";
        throw bad(field, m);
      }
    } else if (a.is_object() && a.contains("key") && a["key"].is_string() &&
               a.contains("values") && a["values"].is_array() && a.size() == 2) {
      if (a["values"].size() > room)
        throw bad(field, std::to_string(a["values"].size()) + " values, more than the " +
                             std::to_string(room) + " points the sweep may still have (at most " +
                             std::to_string(max_points) + " per sweep on the server)");
      out.push_back({a["key"].get<std::string>(), a["values"].get<std::vector<json>>()});
    } else {
      throw bad(field, "got " + show_json(a) +
                           ": allowed \"key=v1,v2,...\", \"key=lo:hi:n[:log]\" or "
                           "{\"key\": \"dotted.key\", \"values\": [...]}");
    }
    points *= std::max<std::size_t>(1, out.back().values.size());
  }
  return out;
}

// 1e13 events: days of a 1e6-disk run; a point that ends.
constexpr std::uint64_t kMaxSweepEvents = 10'000'000'000'000ULL;

RunLength body_length(ObjectReader& in) {
  RunLength length;
  if (in.has("cycles")) {
    double v = 0;
    in.number("cycles", v);
    length.cycles = v;
  }
  if (in.has("time")) {
    double v = 0;
    in.number("time", v);
    length.seconds = v;
  }
  if (in.has("events")) {
    std::uint64_t v = 0;
    in.unsigned_integer("events", v);
    length.events = v;
  }
  if (length.cycles.has_value() + length.seconds.has_value() + length.events.has_value() != 1)
    throw bad("cycles", "give exactly one of \"cycles\", \"time\" (s), \"events\"");
  // As POST .../run bounds cycles: a point of a sweep ends.
  for (const auto& [name, v] : {std::pair{"cycles", length.cycles}, std::pair{"time", length.seconds}})
    if (v && !(*v > 0.0 && *v <= 1e9))
      throw bad(name, "got " + shortest(*v) + ": allowed a number in (0, 1e9]");
  if (length.events && !(*length.events >= 1 && *length.events <= kMaxSweepEvents))
    throw bad("events", "got " + std::to_string(*length.events) + ": allowed an integer from 1 to " +
                            std::to_string(kMaxSweepEvents));
  return length;
}

}  // namespace

/// The status of `job` (under the table's lock), with its points table.
json status_of(const SweepJobs::Job& job, bool with_points);

SweepJobs::SweepJobs(const PresetStore& presets, std::string data_dir, int max_sweeps,
                     int max_points)
    : presets_(presets),
      max_points_(max_points),
      table_(std::move(data_dir), {"sweeps", 'w', "sweep", "sweeps", "/api/sweeps", "max_sweeps", 's'},
             max_sweeps, [this](Job& job, JobTable<Job>::Lock& lock) { return run(job, lock); }) {}

SweepJobs::~SweepJobs() = default;

json SweepJobs::create(const json& body) {
  if (!body.is_object()) throw DomainError(ErrorKind::kBadInput, "expected a JSON object");
  auto job = std::make_shared<Job>();
  ObjectReader in(body, "");
  job->spec.base = base_document(presets_, in, job->preset);
  job->spec.axes = body_axes(in, static_cast<std::size_t>(max_points_));
  if (const json* seeds = in.get("seeds")) {
    if (!seeds->is_array() || seeds->empty())
      throw bad("seeds", "expected a non-empty array of seeds (integers >= 0)");
    for (const json& s : *seeds) {
      if (!s.is_number_unsigned())
        throw bad("seeds", "got " + show_json(s) + ": allowed integers >= 0");
      job->spec.seeds.push_back(s.get<std::uint64_t>());
    }
  }
  job->spec.length = body_length(in);
  // Threads for the sweep's points, as gransim sweep's --jobs; one unless the
  // body asks (the sessions share the cores), at most the core count.
  const int cores = thread_count(0);
  long long jobs = 1;
  if (const json* j = in.get("jobs")) {
    if (!j->is_number_integer() || j->get<long long>() < 1 || j->get<long long>() > cores)
      throw bad("jobs", "got " + show_json(*j) + ": allowed an integer from 1 to " +
                            std::to_string(cores) + " (this machine's cores)");
    jobs = j->get<long long>();
  }
  job->jobs = static_cast<int>(jobs);
  in.ignore({"summary_only"});  // the server keeps no point files
  in.finish();
  // The bound before the plan checks every point.
  std::size_t total = job->spec.seeds.empty() ? 1 : job->spec.seeds.size();
  for (const ParamAxis& a : job->spec.axes) {
    total *= std::max<std::size_t>(1, a.values.size());
    if (total > static_cast<std::size_t>(max_points_))
      throw bad("axes", "the sweep has more than " + std::to_string(max_points_) +
                            " points (axes x seeds): allowed at most " +
                            std::to_string(max_points_) +
                            " points per sweep on the server (gransim sweep takes up to 1000000)");
  }
  // The base's count comes from "set" when it changes one, else the config.
  check_disk_count(job->spec.base, max_disks_, body.contains("set") ? "set" : "config");
  try {
    job->points = plan_sweep(job->spec);
  } catch (const UsageError& e) {
    throw bad_axes(e);
  }
  // An axis (or --set) may change a count: every point is bounded, before
  // any runs.
  for (const SweepPoint& p : job->points) {
    if (requested_disks(p.doc) > max_disks_) {
      throw bad("axes", "point " + point_label(job->spec, p) + ": " +
                            std::to_string(requested_disks(p.doc)) +
                            " disks in all; allowed at most " + std::to_string(max_disks_) +
                            " (--max-disks)");
    }
  }
  job->entries.resize(job->points.size());
  return table_.add(job, [](const Job& j) { return status_of(j, false); });
}

json SweepJobs::get(const std::string& id) const {
  return table_.with(id, [](const Job& job) { return status_of(job, true); });
}

std::string SweepJobs::csv(const std::string& id) const {
  return table_.with(id, [](const Job& job) {
    return sweep_points_csv(job.spec, job.points, job.entries);
  });
}

json SweepJobs::list() const {
  return table_.list([](const Job& job) { return status_of(job, false); });
}

void SweepJobs::remove(const std::string& id) { table_.remove(id); }

json status_of(const SweepJobs::Job& job, bool with_points) {
  const std::size_t total = job.points.size();
  const double seconds = job.elapsed();
  const nlohmann::ordered_json identity = job.spec.identity();
  json s = {{"id", job.id},
            {"state", job.state},
            {"preset", job.preset.empty() ? json() : json(job.preset)},
            {"axes", json(identity["axes"])},
            {"seeds", json(identity["seeds"])},
            {"length", json(identity["length"])},
            {"jobs", job.jobs},
            {"progress",
             {{"points", total},
              {"done", job.done},
              {"failed", job.failed},
              {"fraction", total ? static_cast<double>(job.done + job.failed) / total : 1.0}}},
            {"seconds", seconds},
            {"error", job.error.empty() ? json() : json(job.error)}};
  if (with_points) {
    json points = json::array();
    for (std::size_t k = 0; k < total; ++k) {
      json p = json(sweep_point_json(job.spec, job.points[k], job.entries[k]));
      p.erase("file");  // the server keeps no point files
      points.push_back(std::move(p));
    }
    s["points"] = std::move(points);
  }
  return s;
}

void SweepJobs::Job::save_fields(nlohmann::ordered_json& doc) const {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const SweepEntry& e = entries[k];
    PointOutcome o;
    o.id = k;
    o.ok = e.status == "done";
    o.message = e.message;
    o.wall_seconds = e.wall_seconds;
    o.has_record = e.has_record;
    o.record = e.record;
    nlohmann::ordered_json p = outcome_json(o);
    // A point not finished is pending after a restart.
    p["status"] = e.status == "done" || e.status == "failed" ? e.status : "pending";
    list.push_back(std::move(p));
  }
  doc["sweep"] = spec.identity();
  doc["jobs"] = jobs;
  doc["points"] = std::move(list);
}

int SweepJobs::restore_all(std::ostream& log) {
  return table_.restore_all(log, [](const json& doc, const JobBase& header) {
    auto job = std::make_shared<Job>();
    static_cast<JobBase&>(*job) = header;
    const json& sweep = doc.at("sweep");
    job->spec.base = sweep.at("base");
    for (const json& a : sweep.at("axes"))
      job->spec.axes.push_back({a.at("key").get<std::string>(), a.at("values").get<std::vector<json>>()});
    if (!sweep.at("seeds").is_null()) job->spec.seeds = sweep["seeds"].get<std::vector<std::uint64_t>>();
    const json& len = sweep.at("length");
    if (len.contains("cycles")) job->spec.length.cycles = len["cycles"].get<double>();
    if (len.contains("time")) job->spec.length.seconds = len["time"].get<double>();
    if (len.contains("events")) job->spec.length.events = len["events"].get<std::uint64_t>();
    job->jobs = std::clamp(doc.at("jobs").get<int>(), 1, thread_count(0));
    try {
      job->points = plan_sweep(job->spec);
    } catch (const UsageError& e) {
      throw std::runtime_error(e.message);
    }
    const json& points = doc.at("points");
    if (points.size() != job->points.size())
      throw std::runtime_error(std::to_string(points.size()) + " points, the plan has " +
                               std::to_string(job->points.size()));
    job->entries.resize(job->points.size());
    for (std::size_t k = 0; k < points.size(); ++k) {
      const std::string status = points[k].at("status").get<std::string>();
      if (status != "done" && status != "failed") continue;
      const PointOutcome o = outcome_from_json(points[k]);
      SweepEntry& e = job->entries[k];
      e.status = status;
      e.message = o.message;
      e.wall_seconds = o.wall_seconds;
      e.has_record = o.has_record;
      e.record = o.record;
      (status == "done" ? job->done : job->failed) += 1;
    }
    return job;
  });
}

JobOutcome SweepJobs::run(Job& job, JobTable<Job>::Lock& lock) {
  // job.jobs threads take the points in order, one at a time; a point's
  // record does not depend on which thread ran it.
  JobOutcome out;
  std::size_t next = 0;
  lock.unlock();
  parallel_for(static_cast<std::size_t>(job.jobs), job.jobs, [&](std::size_t) {
    std::unique_lock mine(table_.mutex());
    for (;;) {
      if (job.control.cancelled) out.cancelled = true;
      // Points done before a restart (restore_all) are not run again.
      while (next < job.points.size() &&
             (job.entries[next].status == "done" || job.entries[next].status == "failed"))
        ++next;
      if (out.cancelled || !out.error.empty() || next >= job.points.size()) return;
      const std::size_t k = next++;
      job.entries[k].status = "running";
      mine.unlock();
      PointOutcome o;
      bool stopped = false;
      std::string why;
      try {
        TaskScope scope(job.control);
        o = run_point(job.spec, job.points[k], nullptr);
      } catch (const TaskStopped&) {
        stopped = true;
      } catch (const std::exception& e) {
        why = e.what();
      }
      mine.lock();
      SweepEntry& e = job.entries[k];
      if (stopped || !why.empty()) {
        e.status = "pending";
        out.cancelled = out.cancelled || stopped;
        if (out.error.empty()) out.error = why;
        continue;
      }
      e.status = o.ok ? "done" : "failed";
      e.message = o.message;
      e.wall_seconds = o.wall_seconds;
      e.has_record = o.has_record;
      e.record = o.record;
      (o.ok ? job.done : job.failed) += 1;
      table_.save_locked(job);
    }
  });
  lock.lock();
  return out;
}

}  // namespace gran
