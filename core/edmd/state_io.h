// Save/restore of the engine's whole state to a stream.
//
// Format: plain text, whitespace-separated tokens, one header line
// "gransim-state <version>", then named sections ("@name" tokens) of
// numbers. Every double is written as a C99 hex float (%a), so it reads back
// with the same bits (inf and nan included); integers in decimal. Text keeps
// the file portable and diff-able; hex floats keep it exact. A reader checks
// every section name and throws StateError naming what it expected.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>

#include "core/edmd/config.h"

namespace gran {

struct Observers;

/// A state file that cannot be read: the message says what and where.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StateWriter {
 public:
  explicit StateWriter(std::ostream& out) : out_(out) {}
  void begin(const char* magic, int version);
  void key(const char* name);  ///< starts a section on a new line
  void line();                 ///< a line break (readability only)
  void f64(double v);
  void u64(std::uint64_t v);
  void i64(std::int64_t v);
  void str(const std::string& s);  ///< length-prefixed
  void end();

 private:
  std::ostream& out_;
};

class StateReader {
 public:
  explicit StateReader(std::istream& in) : in_(in) {}
  /// Reads the magic and a version in [oldest, newest]; returns the version.
  int begin(const char* magic, int oldest, int newest);
  int version() const { return version_; }  ///< what begin() read
  void key(const char* name);
  double f64();
  std::uint64_t u64();
  std::int64_t i64();
  std::string str();
  void end();

 private:
  std::string token();
  std::istream& in_;
  std::string section_ = "header";
  int version_ = 0;
};

/// Every field of a SimConfig.
void write_config(StateWriter& w, const SimConfig& c);
SimConfig read_config(StateReader& r);

/// Every tally of the observers (the layout is rebuilt from the config).
void write_observers(StateWriter& w, const Observers& o);
void read_observers(StateReader& r, Observers& o);

}  // namespace gran
