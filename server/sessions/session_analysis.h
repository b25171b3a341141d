// What an analysis of a session needs, decided here and not in the routes
// (server/http/analysis_routes.cpp only parses the query and maps errors):
// the session's series, copied in pieces under its lock; the rules (two
// compartments, enough samples, particles and time averages, energy
// windows, a single-compartment reference session), each refused with a
// DomainError whose message says what is missing and how to get it; and the
// run of the analysis itself as a bounded, cancellable task (AnalysisTasks).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "core/analysis/occupation_series.h"
#include "core/util/format.h"
#include "core/util/task.h"
#include "server/io/errors.h"
#include "server/sessions/analysis_tasks.h"
#include "server/sessions/sample_series.h"
#include "server/sessions/session.h"
#include "server/sessions/session_engine.h"

namespace gran {

class SessionManager;

/// A session's series, as the analyses read it.
struct SessionSeries {
  SeriesLayout layout;
  OccupationSeries series;
};

/// Copies the series under the session's lock, in pieces (never waiting for
/// the engine: the worker appends its samples between two pieces).
SessionSeries copy_series(const Session& session);

/// An upper estimate of the memory an analysis of the session's series holds
/// at its peak, for its reservation (AnalysisTasks::Reservation): the rows
/// copied, the occupation series built from them and, per sample, room for
/// the work and the answer (a spectrum of 2e6 samples peaked at ~350 MB and
/// answered 96 MB; this gives ~620 MB for it, plus a margin for samples
/// taken while it runs).
std::size_t series_analysis_bytes(const Session& session);

/// Conflict (409) unless the series has two compartments and at least
/// `need` samples.
void require_samples(const Session& session, const SessionSeries& s, std::size_t need,
                     const std::string& analysis);

/// The observables of an edmd session that has time averages; a conflict
/// for a mean-field session (no particles) or one not run yet.
nlohmann::json edmd_observables(Session& session, const std::string& analysis);

/// The compartment holding most heavy grains (the last species) on average
/// over the series; -1 when the series is empty.
int full_compartment(const SessionSeries& s);

/// Full windows the energy analysis needs.
inline constexpr std::size_t kMinEnergyWindows = 8;

/// The session's energy windows, once there are enough; a conflict for a
/// mean-field session, another shape than 2 x 2, or fewer than
/// kMinEnergyWindows full windows (the message says how many there are).
EnergyWindows analysable_energy_windows(Session& session);

/// The single-compartment edmd session `id` of GET .../profiles?reference=;
/// bad input naming `reference` otherwise.
std::shared_ptr<Session> profile_reference(SessionManager& sessions, const std::string& id);

/// Runs `fn` as an analysis of `session` on this thread, listed in `tasks`
/// and bounded by them. A cancelled or late task is unavailable (503); what
/// the core refuses about the data (std::invalid_argument and the like) is a
/// conflict (409); domain errors pass as they are.
template <class Fn>
auto run_analysis(AnalysisTasks& tasks, const Session& session, const std::string& analysis, Fn fn)
    -> decltype(fn()) {
  try {
    AnalysisTasks::Ticket ticket(tasks, session.id(), analysis);
    return fn();
  } catch (const DomainError&) {
    throw;
  } catch (const TaskStopped& e) {
    if (e.reason == TaskStopped::Reason::kCancelled) {
      throw DomainError(ErrorKind::kUnavailable, analysis + 
                            ": cancelled (granserve is stopping, or its client hung up)");
    }
    throw DomainError(ErrorKind::kUnavailable, analysis + " took longer than " +
                                                   shortest(tasks.max_seconds()) +
                                                   " s, the limit of --analysis-seconds");
  } catch (const std::exception& e) {
    throw DomainError(ErrorKind::kConflict,
                      analysis + ": the session's data cannot be analysed: " + e.what());
  }
}

}  // namespace gran
