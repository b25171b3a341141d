// The one JSON codec of the engine's Observables (core/edmd/observables.h):
// GET /api/sessions/{id}/observables, the "observables" of gransim run's
// summary line and the analyses that read them back all use these keys
// (docs/api.md, "Observables").
#pragma once

#include <cstddef>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/edmd/config.h"
#include "core/edmd/observables.h"

namespace gran {

/// {"lo", "hi", "counts", "underflow", "overflow"}.
nlohmann::json histogram_json(const Histogram& h);
/// {"z", "density": [species][bin], "temperature": [species][bin]}.
nlohmann::json profiles_json(const Profiles& p);

/// The time averages and counters of a run: species names (from `config`),
/// duration, samples, collisions, base_collisions, energy {injected,
/// dissipated, initial, now}, temperature, pressure (null when undefined),
/// wall_flux, profiles, profiles_by_compartment, vx, vz
/// ([compartment][species] histograms), center_of_mass_x, events_by_kind,
/// stale_events.
nlohmann::json observables_json(const Observables& o, const SimConfig& config);

/// The inverses, for the analyses of a document made by the functions above.
/// Throw nlohmann::json::exception on a key missing or of the wrong type.
Histogram histogram_from_json(const nlohmann::json& j);
Profiles profiles_from_json(const nlohmann::json& j);
/// The v_x time blocks of (compartment, species) from an observables
/// document ("vx_blocks"; none, and looks_per_block 0, for a document
/// written before them).
std::vector<Histogram> vx_blocks_from_json(const nlohmann::json& observables,
                                           std::size_t compartment, std::size_t species,
                                           double& looks_per_block);

}  // namespace gran
