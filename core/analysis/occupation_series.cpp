#include "core/analysis/occupation_series.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gran {

void OccupationSeries::append(double time, const std::vector<double>& row, double cycle_value) {
  if (row.size() != static_cast<std::size_t>(compartments * species))
    throw std::invalid_argument(
        "OccupationSeries::append: row has " + std::to_string(row.size()) +
        " counts, expected compartments * species = " + std::to_string(compartments * species));
  t.push_back(time);
  if (cycle_value >= 0.0) cycle.push_back(cycle_value);
  counts.insert(counts.end(), row.begin(), row.end());
}

OccupationSeries series_from_samples(const std::vector<OccupationSample>& samples) {
  OccupationSeries s;
  if (samples.empty()) return s;
  s.compartments = static_cast<int>(samples.front().counts.size());
  s.species = s.compartments > 0 ? static_cast<int>(samples.front().counts[0].size()) : 0;
  std::vector<double> row;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& c = samples[i].counts;
    row.clear();
    if (static_cast<int>(c.size()) != s.compartments)
      throw std::invalid_argument("series_from_samples: sample " + std::to_string(i) + " has " +
                                  std::to_string(c.size()) + " compartments, the first has " +
                                  std::to_string(s.compartments));
    for (const auto& per_species : c) {
      if (static_cast<int>(per_species.size()) != s.species)
        throw std::invalid_argument(
            "series_from_samples: sample " + std::to_string(i) + " has a compartment with " +
            std::to_string(per_species.size()) + " species, expected " + std::to_string(s.species));
      for (int n : per_species) row.push_back(n);
    }
    s.append(samples[i].t, row, samples[i].cycle);
  }
  return s;
}

void check_series(const OccupationSeries& s) {
  if (s.compartments < 1 || s.species < 1)
    throw std::invalid_argument("series: compartments = " + std::to_string(s.compartments) +
                                ", species = " + std::to_string(s.species) + ": both must be >= 1");
  if (s.counts.size() != s.t.size() * s.compartments * s.species)
    throw std::invalid_argument("series: counts has " + std::to_string(s.counts.size()) +
                                " values, expected samples * compartments * species = " +
                                std::to_string(s.t.size() * s.compartments * s.species));
  if (!s.cycle.empty() && s.cycle.size() != s.t.size())
    throw std::invalid_argument("series: cycle has " + std::to_string(s.cycle.size()) +
                                " values for " + std::to_string(s.t.size()) + " samples");
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (!std::isfinite(s.t[i]))
      throw std::invalid_argument("series: t at sample " + std::to_string(i) + " is not finite");
    if (i > 0 && !(s.t[i] > s.t[i - 1]))
      throw std::invalid_argument("series: t at sample " + std::to_string(i) + " = " +
                                  std::to_string(s.t[i]) + " is not after the previous " +
                                  std::to_string(s.t[i - 1]) + " (must increase strictly)");
  }
  for (std::size_t k = 0; k < s.counts.size(); ++k) {
    if (!std::isfinite(s.counts[k]) || s.counts[k] < 0.0)
      throw std::invalid_argument("series: a count at sample " +
                                  std::to_string(k / (s.compartments * s.species)) + " = " +
                                  std::to_string(s.counts[k]) + ", must be finite and >= 0");
  }
}

std::vector<double> left_fraction(const OccupationSeries& s, int mu) {
  if (mu < 0 || mu >= s.species)
    throw std::invalid_argument("left_fraction: species index " + std::to_string(mu) +
                                " outside [0, " + std::to_string(s.species) + ")");
  std::vector<double> f(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    double total = 0.0;
    for (int a = 0; a < s.compartments; ++a) total += s.count(i, a, mu);
    if (!(total > 0.0))
      throw std::invalid_argument("left_fraction: sample " + std::to_string(i) +
                                  " holds no grain of species " + std::to_string(mu));
    f[i] = s.count(i, 0, mu) / total;
  }
  return f;
}

std::vector<double> series_clock(const OccupationSeries& s, bool use_cycles) {
  if (!use_cycles) return s.t;
  if (s.cycle.size() != s.t.size())
    throw std::invalid_argument(
        "series: the cycle clock was asked for but the series has no cycles");
  return s.cycle;
}

std::string two_compartments_problem(const std::string& analysis, int compartments) {
  if (compartments == 2) return "";
  return analysis + " needs two compartments (left and right); the series has " +
         std::to_string(compartments);
}

}  // namespace gran
