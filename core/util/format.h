// The one number format of the project.
//  - shortest(): in messages and errors, the shortest text that reads back as
//    the same double ("41.2", not "41.200000000000003"), so an error shows the
//    value as the user wrote it.
//  - significant(): in reports and figure labels, `digits` significant
//    digits (printf %g), "n/a" for a value that is not finite.
// JSON bodies carry doubles as nlohmann writes them (round-trip exact) and a
// non-finite value as null (server/io/json_reader.h, json_number()).
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace gran {

inline std::string shortest(double value) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  return ec == std::errc() ? std::string(buf, end) : std::string("?");
}

inline std::string significant(double value, int digits = 3) {
  if (!std::isfinite(value)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  return buf;
}

}  // namespace gran
