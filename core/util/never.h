// The one "never" of the project: +infinity, larger than every finite time
// or cycle. An event that cannot happen, an empty queue slot, a run without
// an end all use it (and JSON shows it as null, server/io/json_reader.h).
#pragma once

#include <limits>

namespace gran {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

}  // namespace gran
