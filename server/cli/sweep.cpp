// gransim sweep's point files, book and local pool: see server/cli/sweep.h (the
// plan, a point's run and its record are server/sweep/sweep_plan.h's).
#include "server/cli/sweep.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/edmd/simulation.h"
#include "core/util/format.h"
#include "core/util/parallel.h"
#include "server/io/atomic_file.h"
#include "server/io/config_json.h"
#include "server/io/json_path.h"
#include "server/io/json_reader.h"
#include "server/io/presets.h"

namespace gran {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

}  // namespace

PointOutcome run_sweep_point(const SweepSpec& spec, const SweepPoint& point, const fs::path& dir) {
  const fs::path file = dir / point.file;
  fs::path part = file;
  part += ".part";
  std::ofstream out(part, std::ios::binary | std::ios::trunc);
  PointOutcome o;
  if (!out) {
    o.id = point.id;
    o.message = "cannot open " + part.string() + " for writing";
    return o;
  }
  if (spec.runner) {
    const auto start = std::chrono::steady_clock::now();
    try {
      o = spec.runner(point, out);
    } catch (const std::exception& e) {
      o = PointOutcome{};
      o.id = point.id;
      o.message = e.what();
    }
    o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  } else {
    o = run_point(spec, point, &out);
  }
  out.close();
  std::error_code ec;
  if (o.file_written && !out) {
    o.ok = false;
    o.has_record = o.file_written = false;
    o.message = "writing " + part.string() + " failed";
  } else if (o.file_written) {
    fs::rename(part, file, ec);
    if (ec) {
      o.ok = false;
      o.has_record = o.file_written = false;
      o.message = "cannot rename " + part.string() + " (" + ec.message() + ")";
    }
  }
  if (!o.file_written) fs::remove(part, ec);
  return o;
}

// --- SweepBook ---------------------------------------------------------------

SweepBook::SweepBook(const SweepSpec& spec, const std::vector<SweepPoint>& points, fs::path dir,
                     bool force, bool progress)
    : spec_(spec), points_(points), dir_(std::move(dir)), progress_(progress),
      entries_(points.size()), start_(std::chrono::steady_clock::now()), last_write_(start_) {
  const fs::path index = dir_ / "index.json";
  std::error_code ec;
  if (fs::exists(index, ec)) {
    nlohmann::json old;
    try {
      old = read_json_file(index);
    } catch (const std::exception& e) {
      if (!force)
        throw UsageError{"--out " + dir_.string() + ": index.json cannot be read (" + e.what() +
                         "); give --force to start the sweep afresh"};
    }
    const ojson mine = spec.identity();
    const bool same = old.is_object() && old.contains("sweep") &&
                      nlohmann::json(mine) == old["sweep"];
    if (!same && !force) {
      std::string what;
      if (old.is_object() && old.contains("sweep") && old["sweep"].is_object()) {
        for (const auto& [k, v] : mine.items()) {
          if (!old["sweep"].contains(k) || nlohmann::json(v) != old["sweep"][k])
            what += (what.empty() ? "" : ", ") + k;
        }
      }
      throw UsageError{"--out " + dir_.string() + " holds a different sweep" +
                       (what.empty() ? std::string() : " (different " + what + ")") +
                       "; give the same command to resume it, --force to replace it, or another --out"};
    }
    if (force && old.is_object() && old.contains("points") && old["points"].is_array()) {
      // The replaced sweep's point files go with it (only names of ours).
      for (const nlohmann::json& p : old["points"]) {
        const nlohmann::json* f = p.is_object() && p.contains("file") ? &p["file"] : nullptr;
        if (f && f->is_string() && f->get<std::string>().rfind("points/p", 0) == 0 &&
            f->get<std::string>().find("..") == std::string::npos)
          fs::remove(dir_ / f->get<std::string>(), ec);
      }
    }
    if (same && !force && old.contains("points") && old["points"].is_array()) {
      for (const nlohmann::json& p : old["points"]) {
        try {
          const PointOutcome o = outcome_from_json(p);
          if (o.id >= points_.size() || p.at("status") != "done") continue;
          if (!fs::exists(dir_ / points_[o.id].file, ec)) continue;  // removed: run it again
          Entry& e = entries_[o.id];
          e.status = "done";
          e.wall_seconds = o.wall_seconds;
          e.has_record = true;
          e.record = o.record;
        } catch (const std::exception&) {
          // A damaged entry: the point runs again.
        }
      }
    }
  }
  fs::create_directories(dir_ / "points", ec);
  if (ec)
    throw UsageError{"--out " + dir_.string() + ": cannot create the directory (" + ec.message() +
                     ")"};
  // Files of points a killed run was writing.
  for (const auto& f : fs::directory_iterator(dir_ / "points", ec))
    if (f.path().extension() == ".part") fs::remove(f.path(), ec);
  for (std::size_t id = 0; id < entries_.size(); ++id)
    if (entries_[id].status != "done") todo_.push_back(id);
  done_ = entries_.size() - todo_.size();
  std::lock_guard<std::mutex> lock(mutex_);
  write_index_locked(true, false);
  if (progress_ && todo_.size() < points_.size())
    std::fprintf(stderr, "gransim sweep: resuming %s: %zu of %zu points done, %zu to run\n",
                 dir_.string().c_str(), points_.size() - todo_.size(), points_.size(),
                 todo_.size());
}

void SweepBook::started(std::size_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_[id].status = "running";
  write_index_locked(false, true);
}

void SweepBook::finished(const PointOutcome& o) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entries_[o.id];
  e.status = o.ok ? "done" : "failed";
  e.message = o.message;
  e.wall_seconds = o.wall_seconds;
  e.has_record = o.has_record;
  e.record = o.record;
  ++finished_now_;
  write_index_locked(false, false);
  (o.ok ? done_ : failed_) += 1;
  if (!progress_) return;
  const std::size_t done = done_, failed = failed_;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double left = elapsed / static_cast<double>(finished_now_) *
                      static_cast<double>(todo_.size() - finished_now_);
  std::string line = "gransim sweep: " + std::to_string(done + failed) + "/" +
                     std::to_string(points_.size()) + " points";
  if (failed) line += " (" + std::to_string(failed) + " failed)";
  line += ", " + significant(elapsed, 3) + " s elapsed, ~" + significant(left, 2) +
          " s left; point " + std::to_string(o.id) + " (" + point_label(spec_, points_[o.id]) +
          ") " + (o.ok ? "done" : "failed: " + o.message) + " in " +
          significant(o.wall_seconds, 3) + " s\n";
  std::fputs(line.c_str(), stderr);
}

void SweepBook::write_index_locked(bool now, bool start) {
  // A point finished is written at once in a sweep of up to 256 points; past
  // that, and for a point started, at most 4 times a second (a rewrite costs
  // O(points) and an fsync); close() writes the last state.
  const auto t = std::chrono::steady_clock::now();
  if (!now && (start || points_.size() > 256) && t - last_write_ < std::chrono::milliseconds(250)) {
    dirty_ = true;
    return;
  }
  ojson list = ojson::array();
  for (std::size_t id = 0; id < points_.size(); ++id)
    list.push_back(sweep_point_json(spec_, points_[id], entries_[id]));
  const ojson index{{"sweep", spec_.identity()},
                    {"config", "each point's config is sweep.base with the point's values set "
                               "at their dotted keys and its seed"},
                    {"points", list}};
  write_file_atomically(dir_ / "index.json", index.dump(1) + "\n");
  last_write_ = t;
  dirty_ = false;
}

int SweepBook::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  write_index_locked(true, false);
  write_file_atomically(dir_ / "points.csv", sweep_points_csv(spec_, points_, entries_));
  int failed = 0;
  for (const Entry& e : entries_) failed += e.status != "done";
  return failed;
}

int run_sweep_local(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                    const fs::path& dir, SweepBook& book, int jobs) {
  const std::vector<std::size_t>& todo = book.todo();
  parallel_for(todo.size(), jobs, [&](std::size_t k) {
    book.started(todo[k]);
    book.finished(run_sweep_point(spec, points[todo[k]], dir));
  });
  return book.close();
}

}  // namespace gran
