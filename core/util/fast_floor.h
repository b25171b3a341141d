// floor() of a double as an integer, without libm. On x86-64 without SSE4.1
// (the default target) std::floor is a call through the PLT; in the event
// queue's day_of() and the exact averages' bin walks it ran once or more per
// event. Same results as static_cast<std::int64_t>(std::floor(u)) for every
// |u| < 2^63 (the callers guard their range); NaN is the caller's to avoid.
#pragma once

#include <cstdint>

namespace gran {

inline std::int64_t floor_int(double u) {
  const std::int64_t j = static_cast<std::int64_t>(u);  // rounds towards zero
  return u < static_cast<double>(j) ? j - 1 : j;
}

}  // namespace gran
