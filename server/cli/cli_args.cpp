// The flag values every gransim subcommand reads the same way: see
// server/cli/cli.h.
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "server/cli/cli.h"

namespace gran {

double parse_number(const std::string& flag, const std::string& text, bool positive) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v) || (positive ? !(v > 0) : v < 0)) {
    throw UsageError{flag + " = " + text + ": allowed " +
                     (positive ? "a finite number > 0" : "a finite number >= 0")};
  }
  return v;
}

std::uint64_t parse_count(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || text[0] == '-') {
    throw UsageError{flag + " = " + text + ": allowed a non-negative integer"};
  }
  return v;
}

int parse_int(const std::string& flag, const std::string& text, int lo, int hi) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v < lo || v > hi)
    throw UsageError{flag + " = " + text + ": allowed an integer in [" + std::to_string(lo) +
                     ", " + std::to_string(hi) + "]"};
  return static_cast<int>(v);
}

std::vector<std::uint64_t> parse_seed_range(const std::string& flag, const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::uint64_t a = parse_count(flag, text.substr(0, colon));
  const std::uint64_t b = colon == std::string::npos ? a : parse_count(flag, text.substr(colon + 1));
  if (b < a || b - a >= 1000)
    throw UsageError{flag + " = " + text + ": allowed S0:S1 with S0 <= S1, at most 1000 seeds"};
  std::vector<std::uint64_t> out;
  for (std::uint64_t s = a; s <= b; ++s) out.push_back(s);
  return out;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    out.push_back(text.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

bool parse_run_length_flag(RunLength& length, const std::string& flag, const ArgValue& value) {
  if (flag == "--cycles") {
    length.cycles = parse_number(flag, value(), false);
  } else if (flag == "--time") {
    length.seconds = parse_number(flag, value(), false);
  } else if (flag == "--events") {
    length.events = parse_count(flag, value());
  } else {
    return false;
  }
  return true;
}

}  // namespace gran
