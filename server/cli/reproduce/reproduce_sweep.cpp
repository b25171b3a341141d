// Batches of gransim reproduce's runs as sweeps: see
// server/cli/reproduce/reproduce_sweep.h.
#include "server/cli/reproduce/reproduce_sweep.h"

#include <exception>
#include <memory>

#include "server/cli/sweep.h"
#include "server/cli/sweep_mpi.h"
#include "server/io/presets.h"

namespace gran {

namespace fs = std::filesystem;

bool reproduce_writes_files() { return !mpi_launched() || launcher_rank() == 0; }

std::vector<SweepPoint> listed_points(SweepSpec& spec, const std::vector<nlohmann::json>& docs,
                                      const std::vector<std::string>& labels) {
  ParamAxis axis;
  axis.key = "run";
  for (const std::string& l : labels) axis.values.push_back(l);
  spec.axes = {axis};
  std::vector<SweepPoint> points(docs.size());
  for (std::size_t k = 0; k < docs.size(); ++k) {
    SweepPoint& p = points[k];
    p.id = k;
    p.values = {labels[k]};
    p.doc = docs[k];
    p.seed = p.doc.value("seed", std::uint64_t{0});
    p.file = sweep_point_file(spec, k, docs.size());
  }
  return points;
}

SweepFiles run_reproduce_sweep(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                               const fs::path& dir, int jobs, bool progress) {
  const auto open_book = [&] {
    try {
      return std::make_unique<SweepBook>(spec, points, dir, false, progress);
    } catch (const UsageError& e) {
      throw UsageError{e.message + " (gransim reproduce keeps its runs there: delete " +
                       dir.string() + " to run them afresh)"};
    }
  };
  if (run_sweep(spec, points, dir, jobs, open_book) == 2)
    throw UsageError{"rank 0 refused " + dir.string()};
  SweepFiles out;
  out.files.assign(points.size(), nullptr);
  out.errors.assign(points.size(), "");
  nlohmann::json index;
  try {
    index = read_json_file(dir / "index.json");
  } catch (const std::exception&) {
    // Each point's message below then says only that its file is missing.
  }
  for (const SweepPoint& p : points) {
    std::error_code ec;
    if (fs::exists(dir / p.file, ec)) {
      try {
        out.files[p.id] = read_json_file(dir / p.file);
        continue;
      } catch (const std::exception& e) {
        out.errors[p.id] = e.what();
        continue;
      }
    }
    std::string why = "no result file " + (dir / p.file).string();
    const nlohmann::json* pts = index.is_object() && index.contains("points") ? &index["points"] : nullptr;
    if (pts && pts->is_array() && p.id < pts->size()) {
      const nlohmann::json& e = (*pts)[p.id];
      if (e.is_object() && e.contains("message") && e["message"].is_string())
        why = e["message"].get<std::string>();
    }
    out.errors[p.id] = why;
  }
  return out;
}

}  // namespace gran
