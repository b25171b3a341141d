#include "server/io/timeseries_io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/io/json_reader.h"
#include "server/io/observables_json.h"

namespace gran {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string show(const nlohmann::json& v) {
  std::string text = v.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

// Reads a finite number from JSON, or throws naming the key.
double json_number(const nlohmann::json& v, const std::string& key, const std::string& name,
                   int line) {
  if (!v.is_number())
    throw SeriesReadError(name, line, "\"" + key + "\" must be a number, got " + show(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw SeriesReadError(name, line, "\"" + key + "\" is not finite");
  return x;
}

double json_count(const nlohmann::json& v, const std::string& key, const std::string& name,
                  int line) {
  const double x = json_number(v, key, name, line);
  if (x < 0.0) throw SeriesReadError(name, line, key + " = " + show(v) + ": a count must be >= 0");
  return x;
}

// Parses a whole token as a finite double.
bool parse_double(const std::string& token, double& out) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size() && errno == 0 && std::isfinite(out);
}

// Which columns of a table hold the counts: side_species (left_light,
// right_heavy; c0_light, c1_light, .. for other than two compartments; the
// issue's left_1, right_2), also in granserve's older names N0_light (n0_light
// for the mean field). Kinetic energies (_kinetic), temperatures (_T) and
// the other columns are not counts.
struct CountColumns {
  int compartments = 0;
  std::vector<std::string> species;
  std::vector<int> index;  ///< column of compartment a, species m at a * S + m
  std::vector<std::string> names;  ///< the same, the column names

  /// Empty compartments when `columns` names no counts; throws a message
  /// (without the file's name) when they do not make a table.
  static CountColumns from(const std::vector<std::string>& columns) {
    CountColumns out;
    std::vector<std::vector<std::pair<std::string, int>>> found;  // per compartment
    bool sides = false, numbered = false;
    auto ends_with = [](const std::string& x, const std::string& tail) {
      return x.size() > tail.size() && x.compare(x.size() - tail.size(), tail.size(), tail) == 0;
    };
    for (int i = 0; i < static_cast<int>(columns.size()); ++i) {
      const std::string& c = columns[static_cast<std::size_t>(i)];
      if (ends_with(c, "_kinetic") || ends_with(c, "_T")) continue;
      int a = -1;
      std::size_t rest = 0;
      if (c.rfind("left_", 0) == 0) {
        a = 0, rest = 5, sides = true;
      } else if (c.rfind("right_", 0) == 0) {
        a = 1, rest = 6, sides = true;
      } else if (c.size() > 2 && (c[0] == 'c' || c[0] == 'N' || c[0] == 'n') &&
                 std::isdigit(static_cast<unsigned char>(c[1]))) {
        std::size_t k = 1;
        a = 0;
        while (k < c.size() && std::isdigit(static_cast<unsigned char>(c[k])) && a < 1000)
          a = 10 * a + (c[k++] - '0');
        if (k >= c.size() || c[k] != '_' || k + 1 == c.size()) continue;
        rest = k + 1, numbered = true;
      } else {
        continue;
      }
      if (rest >= c.size()) continue;
      if (static_cast<int>(found.size()) <= a) found.resize(static_cast<std::size_t>(a) + 1);
      found[static_cast<std::size_t>(a)].emplace_back(c.substr(rest), i);
    }
    if (found.empty()) return out;
    if (sides && numbered)
      throw std::runtime_error("mixes left_/right_ columns with numbered compartments");
    for (const auto& [species, i] : found[0]) out.species.push_back(species);
    const int S = static_cast<int>(out.species.size());
    out.compartments = static_cast<int>(found.size());
    for (int a = 0; a < out.compartments; ++a) {
      const auto& f = found[static_cast<std::size_t>(a)];
      for (int m = 0; m < S; ++m) {
        const std::string& want = out.species[static_cast<std::size_t>(m)];
        auto it = std::find_if(f.begin(), f.end(), [&](const auto& e) { return e.first == want; });
        if (it == f.end() || static_cast<int>(f.size()) != S)
          throw std::runtime_error("compartment " + std::to_string(a) +
                                   " does not have the species of compartment 0 (" + want + ")");
        out.index.push_back(it->second);
        out.names.push_back(columns[static_cast<std::size_t>(it->second)]);
      }
    }
    return out;
  }
};

struct Reader {
  std::string name;
  OccupationSeries series;
  bool have_shape = false;
  bool have_cycle = false;
  enum class Kind { kNone, kRun, kMeanField } kind = Kind::kNone;
  std::vector<double> row;

  void set_shape(int K, int S, int line) {
    if (!have_shape) {
      if (K < 1 || S < 1)
        throw SeriesReadError(name, line, "no compartments or no species in the first sample");
      series.compartments = K;
      series.species = S;
      have_shape = true;
      return;
    }
    if (K != series.compartments || S != series.species)
      throw SeriesReadError(name, line,
                            std::to_string(K) + " compartments x " + std::to_string(S) +
                                " species, but the first sample has " +
                                std::to_string(series.compartments) + " x " +
                                std::to_string(series.species));
  }

  void push(double t, double cycle, bool has_cycle, int line) {
    if (!series.t.empty() && !(t > series.t.back()))
      throw SeriesReadError(name, line,
                            "t = " + std::to_string(t) + " does not increase (previous t = " +
                                std::to_string(series.t.back()) + ")");
    if (series.t.empty()) {
      have_cycle = has_cycle;
    } else if (has_cycle != have_cycle) {
      throw SeriesReadError(name, line,
                            have_cycle ? "\"cycle\" missing (the first sample has one)"
                                       : "\"cycle\" given but the first sample has none");
    }
    series.append(t, row, has_cycle ? cycle : -1.0);
  }

  void json_line(const std::string& text, int line, bool& summary_seen) {
    nlohmann::json j;
    try {
      j = parse_json_text(text, "invalid JSON");
    } catch (const FieldError& e) {
      throw SeriesReadError(name, line, e.what());
    }
    if (!j.is_object()) throw SeriesReadError(name, line, "expected a JSON object, got " + show(j));
    if (summary_seen) throw SeriesReadError(name, line, "data after the {\"summary\": ..} line");
    if (j.contains("summary") || j.contains("page")) {  // a run's summary, a page's note
      summary_seen = true;
      return;
    }
    if (!j.contains("t")) throw SeriesReadError(name, line, "missing \"t\"");
    const double t = json_number(j["t"], "t", name, line);
    double cycle = 0.0;
    const bool has_cycle = j.contains("cycle");
    if (has_cycle) cycle = json_number(j["cycle"], "cycle", name, line);
    row.clear();
    Kind k;
    if (j.contains("compartments")) {
      k = Kind::kRun;
      const nlohmann::json& c = j["compartments"];
      if (!c.is_array() || c.empty())
        throw SeriesReadError(name, line,
                              "\"compartments\" must be a non-empty array, got " + show(c));
      int S = -1;
      for (std::size_t a = 0; a < c.size(); ++a) {
        const std::string key = "compartments[" + std::to_string(a) + "].counts";
        if (!c[a].is_object() || !c[a].contains("counts"))
          throw SeriesReadError(name, line, "missing " + key);
        const nlohmann::json& counts = c[a]["counts"];
        if (!counts.is_array() || counts.empty())
          throw SeriesReadError(name, line,
                                key + " must be a non-empty array, got " + show(counts));
        if (S >= 0 && static_cast<int>(counts.size()) != S)
          throw SeriesReadError(name, line,
                                key + " has " + std::to_string(counts.size()) +
                                    " species, compartment 0 has " + std::to_string(S));
        S = static_cast<int>(counts.size());
        for (std::size_t m = 0; m < counts.size(); ++m)
          row.push_back(json_count(counts[m], key + "[" + std::to_string(m) + "]", name, line));
      }
      set_shape(static_cast<int>(c.size()), S, line);
    } else if (j.contains("n")) {
      k = Kind::kMeanField;
      const nlohmann::json& n = j["n"];
      if (!n.is_array() || n.empty())
        throw SeriesReadError(name, line,
                              "\"n\" must be a non-empty array of arrays, got " + show(n));
      int S = -1;
      for (std::size_t a = 0; a < n.size(); ++a) {
        const std::string key = "n[" + std::to_string(a) + "]";
        if (!n[a].is_array() || n[a].empty())
          throw SeriesReadError(name, line, key + " must be a non-empty array, got " + show(n[a]));
        if (S >= 0 && static_cast<int>(n[a].size()) != S)
          throw SeriesReadError(name, line,
                                key + " has " + std::to_string(n[a].size()) +
                                    " species, n[0] has " + std::to_string(S));
        S = static_cast<int>(n[a].size());
        for (std::size_t m = 0; m < n[a].size(); ++m)
          row.push_back(json_count(n[a][m], key + "[" + std::to_string(m) + "]", name, line));
      }
      set_shape(static_cast<int>(n.size()), S, line);
    } else {
      // A flat line (granserve's ?format=ndjson): the CSV's columns as keys,
      // in their order (which ordered_json keeps; the text parsed above).
      k = Kind::kRun;
      const auto ordered = nlohmann::ordered_json::parse(text);
      std::vector<std::string> keys;
      for (auto it = ordered.begin(); it != ordered.end(); ++it) keys.push_back(it.key());
      CountColumns cols;
      try {
        cols = CountColumns::from(keys);
      } catch (const std::exception& e) {
        throw SeriesReadError(name, line, e.what());
      }
      if (cols.compartments == 0)
        throw SeriesReadError(name, line,
                              "expected \"compartments\" (gransim run), \"n\" (gransim "
                              "meanfield) or count keys like \"left_light\" (granserve's NDJSON)");
      for (const std::string& key : cols.names) row.push_back(json_count(j[key], key, name, line));
      set_shape(cols.compartments, static_cast<int>(cols.species.size()), line);
    }
    if (kind != Kind::kNone && k != kind)
      throw SeriesReadError(name, line, "mixes gransim run and gransim meanfield lines");
    kind = k;
    push(t, cycle, has_cycle, line);
  }
};

std::vector<std::string> split_csv(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(s);
  while (std::getline(is, cur, ',')) out.push_back(trim(cur));
  if (!s.empty() && s.back() == ',') out.push_back("");
  return out;
}

}  // namespace

OccupationSeries read_occupation_series(std::istream& in, const std::string& name) {
  Reader r;
  r.name = name;
  std::string text;
  int line = 0;
  bool json = false, decided = false, summary_seen = false;
  std::size_t width = 0;
  int t_column = -1, cycle_column = -1;
  CountColumns cols;
  while (std::getline(in, text)) {
    ++line;
    const std::string s = trim(text);
    if (s.empty()) continue;
    if (!json && s[0] == '#') continue;  // a page's note, a comment
    if (!decided) {
      decided = true;
      json = s[0] == '{';
      if (!json) {
        const std::vector<std::string> h = split_csv(s);
        const std::string expect =
            "a column t and counts named side_species (t,left_light,left_heavy,right_light,"
            "right_heavy as granserve writes, or t,left_1,left_2,right_1,right_2)";
        for (int i = 0; i < static_cast<int>(h.size()); ++i) {
          if (h[static_cast<std::size_t>(i)] == "t") t_column = i;
          if (h[static_cast<std::size_t>(i)] == "cycle") cycle_column = i;
        }
        try {
          cols = CountColumns::from(h);
        } catch (const std::exception& e) {
          throw SeriesReadError(name, line, "CSV header \"" + s + "\": " + e.what());
        }
        if (t_column < 0 || cols.compartments == 0)
          throw SeriesReadError(name, line, "CSV header \"" + s + "\": expected " + expect);
        width = h.size();
        r.set_shape(cols.compartments, static_cast<int>(cols.species.size()), line);
        continue;
      }
    }
    if (json) {
      r.json_line(s, line, summary_seen);
      continue;
    }
    const std::vector<std::string> cells = split_csv(s);
    if (cells.size() != width)
      throw SeriesReadError(name, line,
                            std::to_string(cells.size()) + " columns, the header has " +
                                std::to_string(width));
    double t = 0.0;
    const std::string& tc = cells[static_cast<std::size_t>(t_column)];
    if (!parse_double(tc, t))
      throw SeriesReadError(name, line, "t = \"" + tc + "\" is not a finite number");
    double cycle = 0.0;
    if (cycle_column >= 0) {
      const std::string& cc = cells[static_cast<std::size_t>(cycle_column)];
      if (!parse_double(cc, cycle))
        throw SeriesReadError(name, line, "cycle = \"" + cc + "\" is not a finite number");
    }
    r.row.clear();
    for (std::size_t k = 0; k < cols.index.size(); ++k) {
      const std::string& cell = cells[static_cast<std::size_t>(cols.index[k])];
      const std::string& col = cols.names[k];
      double v = 0.0;
      if (!parse_double(cell, v))
        throw SeriesReadError(name, line, col + " = \"" + cell + "\" is not a finite number");
      if (v < 0.0)
        throw SeriesReadError(name, line, col + " = " + cell + ": a count must be >= 0");
      r.row.push_back(v);
    }
    r.push(t, cycle, cycle_column >= 0, line);
  }
  if (r.series.t.empty()) throw SeriesReadError(name, line, "no samples");
  return r.series;
}

OccupationSeries read_occupation_series_file(const std::string& path) {
  if (path == "-") return read_occupation_series(std::cin, "stdin");
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path + " for reading");
  return read_occupation_series(f, path);
}

namespace {

// A histogram object {"lo", "hi", "counts", "underflow"?, "overflow"?}.
Histogram json_histogram(const nlohmann::json& j, const std::string& where, const std::string& name,
                         int line, double& outside) {
  if (!j.is_object()) throw SeriesReadError(name, line, where + ": expected a histogram object");
  for (const char* key : {"lo", "hi", "counts"})
    if (!j.contains(key)) throw SeriesReadError(name, line, where + ": missing \"" + key + "\"");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "lo" && it.key() != "hi" && it.key() != "counts" && it.key() != "underflow" &&
        it.key() != "overflow")
      throw SeriesReadError(name, line,
                            where + ": unknown key \"" + it.key() +
                                "\" (allowed: lo, hi, counts, underflow, overflow)");
  Histogram h;
  h.lo = json_number(j["lo"], where + ".lo", name, line);
  h.hi = json_number(j["hi"], where + ".hi", name, line);
  if (!(h.hi > h.lo)) throw SeriesReadError(name, line, where + ": hi must exceed lo");
  if (!j["counts"].is_array() || j["counts"].size() < 2)
    throw SeriesReadError(name, line,
                          where + ": \"counts\" must be an array of at least 2 numbers");
  for (std::size_t k = 0; k < j["counts"].size(); ++k)
    h.counts.push_back(
        json_count(j["counts"][k], where + ".counts[" + std::to_string(k) + "]", name, line));
  outside = 0.0;
  for (const char* key : {"underflow", "overflow"})
    if (j.contains(key)) outside += json_count(j[key], where + "." + key, name, line);
  return h;
}

}  // namespace

VelocityInput read_velocity_input(std::istream& in, const std::string& name) {
  VelocityInput v;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::string s = trim(text);
    if (s.empty() || s[0] == '#') continue;
    if (s[0] == '{' && v.samples.empty()) {
      // JSON: the rest of the stream is one object (it may span lines), or
      // gransim run NDJSON whose last line is the summary.
      const int first_line = line;
      std::vector<std::string> lines = {s};
      std::string more;
      while (std::getline(in, more)) lines.push_back(more);
      std::string all;
      for (const std::string& l : lines) all += l + "\n";
      // Untrusted text: parse_json_text bounds the depth; a failure here
      // means "not one JSON document", and the last line is tried as a run's
      // summary instead.
      auto parse_or_discard = [](const std::string& text) {
        try {
          return parse_json_text(text, "input");
        } catch (const FieldError&) {
          return nlohmann::json(nlohmann::json::value_t::discarded);
        }
      };
      nlohmann::json j = parse_or_discard(all);
      int at = first_line;
      if (j.is_discarded()) {
        std::size_t last = lines.size();
        while (last > 0 && trim(lines[last - 1]).empty()) --last;
        at = first_line + static_cast<int>(last) - 1;
        j = parse_or_discard(lines[last - 1]);
        if (j.is_discarded() || !j.is_object() || !j.contains("summary"))
          throw SeriesReadError(name, at,
                                "neither one JSON histogram object nor gransim run NDJSON ending "
                                "with a {\"summary\": ..} line");
      }
      if (j.is_object() && j.contains("summary")) {
        const nlohmann::json& sum = j["summary"];
        // summary.observables.vx since the one Observables codec; files of
        // an older gransim hold summary.histograms.vx.
        const char* parent = nullptr;
        for (const char* p : {"observables", "histograms"}) {
          if (!parent && sum.is_object() && sum.contains(p) && sum[p].is_object() &&
              sum[p].contains("vx")) {
            parent = p;
          }
        }
        if (!parent) throw SeriesReadError(name, at, "the summary has no observables.vx");
        const std::string key = "summary." + std::string(parent) + ".vx";
        const nlohmann::json& vx = sum[parent]["vx"];
        if (!vx.is_array() || vx.empty())
          throw SeriesReadError(name, at, key + " must be a non-empty array");
        v.kind = VelocityInput::Kind::kRun;
        for (std::size_t a = 0; a < vx.size(); ++a) {
          if (!vx[a].is_array())
            throw SeriesReadError(name, at,
                                  key + "[" + std::to_string(a) +
                                      "] must be an array (one histogram per species)");
          v.vx.emplace_back();
          v.vx_outside.emplace_back();
          for (std::size_t m = 0; m < vx[a].size(); ++m) {
            double outside = 0.0;
            v.vx.back().push_back(json_histogram(
                vx[a][m],
                key + "[" + std::to_string(a) + "][" + std::to_string(m) + "]", name,
                at, outside));
            v.vx_outside.back().push_back(outside);
          }
        }
        v.vx_blocks.assign(v.vx.size(), {});
        for (std::size_t a = 0; a < v.vx.size(); ++a) {
          for (std::size_t m = 0; m < v.vx[a].size(); ++m) {
            try {
              v.vx_blocks[a].push_back(
                  vx_blocks_from_json(sum[parent], a, m, v.vx_block_looks));
            } catch (const nlohmann::json::exception& e) {
              throw SeriesReadError(name, at,
                                    "summary." + std::string(parent) + ".vx_blocks: " + e.what());
            }
          }
        }
        return v;
      }
      v.kind = VelocityInput::Kind::kHistogram;
      v.histogram = json_histogram(j, "histogram", name, at, v.outside);
      return v;
    }
    double x = 0.0;
    if (!parse_double(s, x))
      throw SeriesReadError(name, line,
                            "\"" + (s.size() > 40 ? s.substr(0, 37) + "..." : s) +
                                "\" is not a velocity (one finite number a line)");
    v.samples.push_back(x);
  }
  if (v.samples.empty()) throw SeriesReadError(name, line, "no velocity samples");
  return v;
}

VelocityInput read_velocity_input_file(const std::string& path) {
  if (path == "-") return read_velocity_input(std::cin, "stdin");
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path + " for reading");
  return read_velocity_input(f, path);
}

}  // namespace gran
