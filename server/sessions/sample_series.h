// The time series a session keeps: one flat row of numbers per sample, laid
// out by the model, and its JSON and CSV forms. Rows are plain doubles so that
// a session keeps every sample of a long run compactly and streams them to any
// number of clients without touching the engine.
//
// Row layout, edmd (K compartments, S species):
//   t, cycle, events, amplitude, frequency, r, counts[K][S], kinetic[K][S],
//   kinetic_total, potential_total
// Row layout, meanfield:
//   t, R_MF, r, n[K][S], T[K][S]
// The drive (amplitude, frequency, r; R_MF and r for the mean field) in force
// when a sample was taken is part of its row: a change made while a session
// runs shows in the series exactly where it happened.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace gran {

enum class SessionModel { kEdmd, kMeanField };
const char* to_string(SessionModel model);

struct SeriesLayout {
  SessionModel model = SessionModel::kEdmd;
  int compartments = 2;
  std::vector<std::string> species;  ///< names, in order

  int species_count() const { return static_cast<int>(species.size()); }
  /// Numbers per row.
  int width() const;
  /// Column names of the CSV form (after "seq"): t, cycle, events, amplitude,
  /// frequency, r, left_light, .., left_light_kinetic, .., kinetic_total,
  /// potential_total (meanfield: t, R_MF, r, left_light, .., left_light_T, ..).
  std::vector<std::string> columns() const;
  /// Index of the first per-compartment block (counts or n).
  int counts_offset() const { return model == SessionModel::kEdmd ? 6 : 3; }
};

/// Appends one sample as a JSON object:
/// edmd {"seq", "t", "cycle", "events", "drive": {"amplitude", "frequency"}, "r",
///       "compartments": [{"counts": [..], "kinetic": [..]}], "kinetic_total",
///       "potential_total"};
/// meanfield {"seq", "t", "cycle" (= t, in tau_s), "R_MF", "r",
///       "compartments": [{"counts": [n..], "temperature": [T..]}]}.
void append_sample_json(std::string& out, const SeriesLayout& layout, std::uint64_t seq,
                        const double* row);

/// The CSV header line "seq,<columns>\n".
std::string csv_header(const SeriesLayout& layout);
/// Appends one CSV line.
void append_sample_csv(std::string& out, const SeriesLayout& layout, std::uint64_t seq,
                       const double* row);

/// Appends a number in its shortest round-trip form; NaN and infinities as null.
void append_number(std::string& out, double x);
/// The same without an exponent (100000, 0.25) up to 1e15, for cycles.
void append_plain(std::string& out, double x);


/// `cycles` on the sampling grid (every `every` cycles) when it is within
/// round-off of it (a chunk ends a hair, 1e-9 of the clock `at`, past a
/// sample), as at every sample; else `cycles` unchanged.
inline double snap_cycle(double cycles, double every, double at) {
  const double snapped = std::round(cycles / every) * every;
  return std::fabs(cycles - snapped) <= 1e-8 * std::max(1.0, std::fabs(at)) ? snapped : cycles;
}

}  // namespace gran
