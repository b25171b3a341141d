// A bad command line, of gransim or granserve: main prints the message with
// the usage and exits 2.
#pragma once

#include <string>

namespace gran {

struct UsageError {
  std::string message;
};

}  // namespace gran
