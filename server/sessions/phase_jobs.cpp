#include "server/sessions/phase_jobs.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <string>
#include <utility>

#include "core/meanfield/phase_diagram.h"
#include "core/util/parallel.h"
#include "server/io/errors.h"
#include "server/io/json_reader.h"
#include "server/io/mean_field_json.h"

namespace gran {

using nlohmann::json;

struct PhaseJobs::Job : JobBase {
  json doc;  // the resolved document (preset + config)
  PhaseSweep sweep;
  std::atomic<int> runs{0};
  std::atomic<bool> cancel{false};
  nlohmann::ordered_json result;

  void request_cancel() { cancel = true; }  // a running job stops before its next run
  void save_fields(nlohmann::ordered_json& out) const {
    out["document"] = doc;
    out["runs"] = runs.load();
    out["result"] = state == "done" ? result : nlohmann::ordered_json();
  }
};

namespace {

/// The body's document: the preset (a mean-field one) with `config` merged
/// in as a JSON merge patch, as POST /api/sessions does.
json resolve_document(const PresetStore& presets, const json& body, std::string& preset) {
  ObjectReader in(body, "");
  in.string("preset", preset);
  json doc;
  if (!preset.empty()) {
    if (!presets.contains(preset)) {
      throw DomainError(ErrorKind::kBadInput, "preset = \"" + preset + "\": no such preset; GET /api/presets lists them",
                     "preset");
    }
    doc = presets.load(preset);
    const std::string model = doc.value("model", "");
    if (model != "meanfield") {
      throw DomainError(ErrorKind::kBadInput, "preset = \"" + preset +
                         "\": a phase diagram needs a mean-field preset "
                         "(phase1, phase2, or mft_solut-* with a config.sweep); this one is \"" +
                         model + "\"",
                     "preset");
    }
  } else {
    doc = {{"model", "meanfield"}};
  }
  if (const json* config = in.get("config")) {
    if (!config->is_object()) throw FieldError("config", "expected an object of preset keys");
    if (config->contains("model") && (*config)["model"] != "meanfield") {
      throw FieldError("config.model", "got " + show_json((*config)["model"]) +
                                           ": phase diagrams are of the mean-field model");
    }
    doc.merge_patch(*config);
  }
  in.finish();
  return doc;
}

/// The sweep of `doc` within the server's bounds; DomainError 400 naming the
/// config key.
PhaseSweep server_sweep(const json& doc) {
  PhaseSweep sweep;
  try {
    sweep = phase_sweep_from_json(doc);
  } catch (const FieldError& e) {
    // The grid's range is gransim phase's; the server's bound is lower.
    const bool grid = e.field() == "sweep.nx" || e.field() == "sweep.ny";
    throw DomainError(ErrorKind::kBadInput, "config." + std::string(e.what()) +
                       (grid ? " (on the server at most " + std::to_string(kMaxPhaseGrid) + ")"
                             : ""),
                   "config" + (e.field().empty() ? "" : "." + e.field()));
  }
  for (const auto& [name, n] : {std::pair{"nx", sweep.nx}, std::pair{"ny", sweep.ny}}) {
    if (n > kMaxPhaseGrid) {
      throw DomainError(ErrorKind::kBadInput, std::string("config.sweep.") + name + " = " + std::to_string(n) +
                         ": allowed at most " + std::to_string(kMaxPhaseGrid) +
                         " on the server (gransim phase takes up to 1024)",
                     std::string("config.sweep.") + name);
    }
  }
  // One thread unless the body asks: the sessions share the cores.
  const int cores = thread_count(0);
  if (!doc["sweep"].contains("threads")) {
    sweep.threads = 1;
  } else if (sweep.threads > cores) {
    throw DomainError(ErrorKind::kBadInput, "config.sweep.threads = " + std::to_string(sweep.threads) +
                       ": allowed 0 (all cores) to " + std::to_string(cores),
                   "config.sweep.threads");
  }
  return sweep;
}

}  // namespace

/// The status of `job` (under the table's lock), with its result once done.
json status_of(const PhaseJobs::Job& job, bool with_result);

PhaseJobs::PhaseJobs(const PresetStore& presets, std::string data_dir, int max_jobs)
    : presets_(presets),
      table_(std::move(data_dir),
             {"phase-diagrams", 'p', "phase diagram", "phase-diagram jobs", "/api/phase-diagrams",
              "max_jobs"},
             max_jobs, [this](Job& job, JobTable<Job>::Lock& lock) { return run(job, lock); }) {}

PhaseJobs::~PhaseJobs() = default;

json PhaseJobs::create(const json& body) {
  if (!body.is_object()) throw DomainError(ErrorKind::kBadInput, "expected a JSON object");
  auto job = std::make_shared<Job>();
  job->doc = resolve_document(presets_, body, job->preset);
  job->sweep = server_sweep(job->doc);
  return table_.add(job, [](const Job& j) { return status_of(j, false); });
}

json PhaseJobs::get(const std::string& id) const {
  return table_.with(id, [](const Job& job) { return status_of(job, true); });
}

json PhaseJobs::list() const {
  return table_.list([](const Job& job) { return status_of(job, false); });
}

void PhaseJobs::remove(const std::string& id) { table_.remove(id); }

int PhaseJobs::restore_all(std::ostream& log) {
  return table_.restore_all(log, [](const json& doc, const JobBase& header) {
    auto job = std::make_shared<Job>();
    static_cast<JobBase&>(*job) = header;
    job->doc = doc.at("document");
    // The server's bounds again (a file is input like a request body), but a
    // job saved on a machine with more cores runs on the cores there are.
    if (auto sw = job->doc.find("sweep"); sw != job->doc.end() && sw->is_object()) {
      if (auto th = sw->find("threads"); th != sw->end() && th->is_number_integer() &&
                                         th->get<long long>() > thread_count(0))
        *th = thread_count(0);
    }
    try {
      job->sweep = server_sweep(job->doc);
    } catch (const DomainError& e) {
      throw std::runtime_error(e.what());
    }
    if (job->state == "done") {
      const json& result = doc.at("result");
      if (!result.is_object()) throw std::runtime_error("a done job without its result");
      job->result = nlohmann::ordered_json(result);
      job->runs = doc.at("runs").get<int>();
    }
    return job;
  });
}

json status_of(const PhaseJobs::Job& job, bool with_result) {
  const int grid_runs = job.sweep.nx * job.sweep.ny;
  const int runs = job.runs.load();
  json s = {{"id", job.id},
            {"state", job.state},
            {"preset", job.preset.empty() ? json() : json(job.preset)},
            {"figure", job.doc.contains("figure") ? job.doc["figure"] : json()},
            {"axis", to_string(job.sweep.axis)},
            {"grid", {{"nx", job.sweep.nx}, {"ny", job.sweep.ny}}},
            {"threads", job.sweep.threads},
            {"progress",
             {{"runs", runs},
              {"grid_runs", grid_runs},
              {"grid_fraction", std::min(1.0, static_cast<double>(runs) / grid_runs)}}},
            {"seconds", job.elapsed()},
            {"error", job.error.empty() ? json() : json(job.error)}};
  if (with_result && job.state == "done") s["result"] = job.result;
  return s;
}

JobOutcome PhaseJobs::run(Job& job, JobTable<Job>::Lock& lock) {
  PhaseSweep sweep = job.sweep;
  sweep.runs_done = &job.runs;
  sweep.cancel = &job.cancel;
  lock.unlock();
  JobOutcome out;
  nlohmann::ordered_json result;
  try {
    result = phase_document_json(compute_phase_diagram(sweep), job.preset, job.doc);
  } catch (const PhaseSweepCancelled&) {
    out.cancelled = true;
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  lock.lock();
  job.result = std::move(result);
  return out;
}

}  // namespace gran
