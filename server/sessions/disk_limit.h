// The bound on the disks one event-driven config may ask for (--max-disks),
// checked on the JSON before anything is allocated, on every path that sets
// a disk count: a create, a restore, a PATCH of an idle session, a sweep's
// base and each of its points.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace gran {

/// The disks `config` asks for: its species' counts, each read as the config
/// reader reads an integer (an integral number, 1500 or 1500.0). What the
/// reader would refuse (a string, 1.5, a negative count) counts 0 here and
/// is refused by it.
long long requested_disks(const nlohmann::json& config);

/// Throws DomainError (bad input, field `field`.species) naming the total and
/// the bound when `config` asks for more than `max_disks` disks.
void check_disk_count(const nlohmann::json& config, long long max_disks, const std::string& field);

}  // namespace gran
