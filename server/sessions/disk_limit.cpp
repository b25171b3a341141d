#include "server/sessions/disk_limit.h"

#include <cmath>

#include "server/io/errors.h"

namespace gran {

long long requested_disks(const nlohmann::json& config) {
  if (!config.is_object() || !config.contains("species") || !config["species"].is_array()) return 0;
  long long total = 0;
  for (const nlohmann::json& s : config["species"]) {
    if (!s.is_object() || !s.contains("count")) continue;
    const nlohmann::json& c = s["count"];
    double n = 0.0;
    if (c.is_number_integer())
      n = static_cast<double>(c.get<long long>());
    else if (c.is_number_float() && std::floor(c.get<double>()) == c.get<double>())
      n = c.get<double>();
    if (!(n > 0.0)) continue;
    // Saturate instead of overflowing: any count this large is refused.
    if (n >= 9e18 || static_cast<double>(total) + n >= 9e18) return INT64_MAX;
    total += static_cast<long long>(n);
  }
  return total;
}

void check_disk_count(const nlohmann::json& config, long long max_disks, const std::string& field) {
  const long long total = requested_disks(config);
  if (total > max_disks) {
    throw DomainError(ErrorKind::kBadInput,
                      field + ".species: " + std::to_string(total) +
                          " disks in all; allowed at most " + std::to_string(max_disks) +
                          " (--max-disks)",
                      field + ".species");
  }
}

}  // namespace gran
