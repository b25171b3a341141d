#include "server/sessions/session_analysis.h"

#include <algorithm>

#include <cstdint>
#include <vector>

#include "server/sessions/session_manager.h"

namespace gran {

std::size_t series_analysis_bytes(const Session& session) {
  const SeriesLayout layout = session.layout();
  const std::size_t n = session.sample_count() + 65536;  // samples taken meanwhile
  const std::size_t row = static_cast<std::size_t>(std::max(1, layout.width())) * sizeof(double);
  const std::size_t series =
      static_cast<std::size_t>(layout.compartments * static_cast<int>(layout.species.size()) + 1) *
      sizeof(double);
  return n * (row + series + 200);
}

SessionSeries copy_series(const Session& session) {
  SessionSeries s;
  std::vector<double> rows;
  // In pieces, so that the session's lock is never held for long: the worker
  // appends its samples between two pieces. Samples taken meanwhile join in.
  constexpr std::uint64_t kPiece = 1 << 15;
  std::uint64_t next = 0;
  for (;;) {
    const std::size_t before = rows.size();
    next = session.copy_rows(next, kPiece, rows, &s.layout);
    if (rows.size() - before < kPiece * static_cast<std::size_t>(s.layout.width())) break;
  }
  const int K = s.layout.compartments;
  const int S = s.layout.species_count();
  const std::size_t width = static_cast<std::size_t>(s.layout.width());
  const std::size_t n = width ? rows.size() / width : 0;
  const bool edmd = s.layout.model == SessionModel::kEdmd;
  const int off = s.layout.counts_offset();
  s.series.compartments = K;
  s.series.species = S;
  s.series.t.reserve(n);
  s.series.cycle.reserve(n);
  s.series.counts.reserve(n * static_cast<std::size_t>(K * S));
  for (std::size_t i = 0; i < n; ++i) {
    const double* row = rows.data() + i * width;
    s.series.t.push_back(row[0]);
    s.series.cycle.push_back(edmd ? row[1] : row[0]);  // the mean field: t in tau_s
    for (int k = 0; k < K * S; ++k) s.series.counts.push_back(row[off + k]);
  }
  return s;
}

void require_samples(const Session& session, const SessionSeries& s, std::size_t need,
                     const std::string& analysis) {
  if (const std::string why = two_compartments_problem(analysis, s.layout.compartments); !why.empty()) {
    throw DomainError(ErrorKind::kConflict, why + " (session " + session.id() + ")");
  }
  if (s.series.size() < need) {
    throw DomainError(ErrorKind::kConflict, analysis + " needs at least " + std::to_string(need) +
                                                " samples; session " + session.id() + " has " +
                                                std::to_string(s.series.size()) +
                                                " (run it longer)");
  }
}

nlohmann::json edmd_observables(Session& session, const std::string& analysis) {
  if (session.model() != SessionModel::kEdmd) {
    throw DomainError(ErrorKind::kConflict,
                      analysis + " needs particles: session " + session.id() +
                          " runs the mean-field model, which has no velocities or profiles");
  }
  nlohmann::json obs = session.observables();  // a copy made by the worker; the fit runs here
  if (obs.value("samples", 0) == 0) {
    throw DomainError(ErrorKind::kConflict, analysis + " needs time averages; session " +
                                                session.id() + " has none yet (run it)");
  }
  return obs;
}

int full_compartment(const SessionSeries& s) {
  const int K = s.series.compartments, S = s.series.species;
  if (s.series.size() == 0 || S == 0) return -1;
  int best = 0;
  double best_sum = -1.0;
  for (int a = 0; a < K; ++a) {
    double sum = 0.0;
    for (std::size_t i = 0; i < s.series.size(); ++i) sum += s.series.count(i, a, S - 1);
    if (sum > best_sum) best = a, best_sum = sum;
  }
  return best;
}

EnergyWindows analysable_energy_windows(Session& session) {
  if (session.model() != SessionModel::kEdmd) {
    throw DomainError(ErrorKind::kConflict, "energy: session " + session.id() +
                                                " runs the mean-field model, which has no collisions");
  }
  EnergyWindows w = session.energy_windows();
  if (!w.unavailable.empty()) {
    throw DomainError(ErrorKind::kConflict, "energy: session " + session.id() + ": " + w.unavailable);
  }
  if (w.full.size() < kMinEnergyWindows) {
    throw DomainError(
        ErrorKind::kConflict,
        "energy: dK1, dK2 against N~ need at least " + std::to_string(kMinEnergyWindows) +
            " windows of " + shortest(w.window_cycles) + " cycles with a full compartment; session " +
            session.id() + " has " + std::to_string(w.full.size()) + " (of " +
            std::to_string(w.closed) + " windows, " + std::to_string(w.split) +
            " with the heavy grains split evenly): run it longer");
  }
  return w;
}

std::shared_ptr<Session> profile_reference(SessionManager& sessions, const std::string& id) {
  std::shared_ptr<Session> reference;
  try {
    reference = sessions.get(id);
  } catch (const DomainError&) {
    throw DomainError(ErrorKind::kBadInput, "reference = \"" + id + "\": no such session",
                      "reference");
  }
  if (reference->layout().compartments != 1 || reference->model() != SessionModel::kEdmd) {
    throw DomainError(ErrorKind::kBadInput,
                      "reference = \"" + id +
                          "\": allowed an edmd session with compartments = 1 (the "
                          "single-compartment reference run)",
                      "reference");
  }
  return reference;
}

}  // namespace gran
