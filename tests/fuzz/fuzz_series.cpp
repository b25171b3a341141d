// libFuzzer target: what gransim analyze reads (occupation series as CSV or
// NDJSON, velocity samples or histograms). Any input must end in a series or
// a SeriesReadError / std::runtime_error naming the line.
#include <cstdint>
#include <sstream>
#include <string>

#include "server/io/timeseries_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  {
    std::istringstream in(text);
    try {
      (void)gran::read_occupation_series(in, "fuzz");
    } catch (const std::runtime_error&) {
    } catch (const std::invalid_argument&) {
    }
  }
  {
    std::istringstream in(text);
    try {
      (void)gran::read_velocity_input(in, "fuzz");
    } catch (const std::runtime_error&) {
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
