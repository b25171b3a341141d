// Numbers in messages: the shortest text that reads back as the same double
// ("41.2", not "41.200000000000003"), so an error shows the value as the
// user wrote it.
#pragma once

#include <charconv>
#include <string>

namespace gran {

inline std::string shortest(double value) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  return ec == std::errc() ? std::string(buf, end) : std::string("?");
}

}  // namespace gran
