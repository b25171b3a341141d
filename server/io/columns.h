// The one column schema of occupation series: a count (or its energy) is
// named side_species, compartment by side and species by name, e.g.
// left_light, right_heavy; c0_light, c1_light, .. when there are not two
// compartments. The same names in granserve's CSV and NDJSON, gransim run's
// NDJSON, the page's labels, gransim analyze's input and the Python client.
#pragma once

#include <string>

namespace gran {

/// "left" and "right" of two compartments; "c0", "c1", .. otherwise.
inline std::string compartment_name(int a, int compartments) {
  if (compartments == 2) return a == 0 ? "left" : "right";
  std::string name("c");  // (not "c" + ...: GCC 12 warns a false -Wrestrict)
  name += std::to_string(a);
  return name;
}

/// compartment_name + "_" + species + suffix (left_heavy, left_heavy_kinetic).
inline std::string count_column(int a, int compartments, const std::string& species,
                                const char* suffix = "") {
  std::string name = compartment_name(a, compartments);
  name += '_';
  name += species;
  name += suffix;
  return name;
}

}  // namespace gran
