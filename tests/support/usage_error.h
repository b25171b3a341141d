// The message of the UsageError a command-line call throws, for the CLI
// tests ("" when it throws none).
#pragma once

#include <string>

#include "server/io/usage_error.h"

namespace gran::test {

template <class F>
std::string usage_error(F&& f) {
  try {
    f();
  } catch (const gran::UsageError& e) {
    return e.message;
  }
  return "";
}

}  // namespace gran::test
