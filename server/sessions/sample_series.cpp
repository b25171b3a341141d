#include "server/sessions/sample_series.h"

#include "server/io/columns.h"

#include <charconv>
#include <cmath>

namespace gran {

const char* to_string(SessionModel model) {
  return model == SessionModel::kEdmd ? "edmd" : "meanfield";
}

int SeriesLayout::width() const {
  const int ks = compartments * species_count();
  return model == SessionModel::kEdmd ? 6 + 2 * ks + 2 : 3 + 2 * ks;
}

std::vector<std::string> SeriesLayout::columns() const {
  std::vector<std::string> cols;
  const bool edmd = model == SessionModel::kEdmd;
  if (edmd) {
    cols = {"t", "cycle", "events", "amplitude", "frequency", "r"};
  } else {
    cols = {"t", "R_MF", "r"};
  }
  // Counts (n), then kinetic energies (temperatures): side_species, e.g.
  // left_light, then left_light_kinetic (left_light_T).
  for (const char* suffix : {"", edmd ? "_kinetic" : "_T"}) {
    for (int a = 0; a < compartments; ++a) {
      for (const std::string& s : species) {
        cols.push_back(count_column(a, compartments, s, suffix));
      }
    }
  }
  if (edmd) {
    cols.push_back("kinetic_total");
    cols.push_back("potential_total");
  }
  return cols;
}

void append_number(std::string& out, double x) {
  if (!std::isfinite(x)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, ec == std::errc() ? end : buf);
}

void append_plain(std::string& out, double x) {
  if (!std::isfinite(x) || std::fabs(x) > 1e15) {
    append_number(out, x);
    return;
  }
  char buf[48];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed);
  out.append(buf, ec == std::errc() ? end : buf);
}

namespace {

void append_integer(std::string& out, double x) {
  if (!std::isfinite(x) || std::fabs(x) > 9.0e15) {
    append_number(out, x);
    return;
  }
  char buf[24];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(x));
  out.append(buf, end);
}

void append_uint(std::string& out, std::uint64_t x) {
  char buf[24];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, end);
}

void append_block(std::string& out, const double* values, int n, bool integral) {
  out += '[';
  for (int i = 0; i < n; ++i) {
    if (i) out += ',';
    integral ? append_integer(out, values[i]) : append_number(out, values[i]);
  }
  out += ']';
}

}  // namespace

void append_sample_json(std::string& out, const SeriesLayout& layout, std::uint64_t seq,
                        const double* row) {
  const int K = layout.compartments;
  const int S = layout.species_count();
  const double* counts = row + layout.counts_offset();
  const double* energy = counts + K * S;
  out += "{\"seq\":";
  append_uint(out, seq);
  out += ",\"t\":";
  append_number(out, row[0]);
  if (layout.model == SessionModel::kEdmd) {
    out += ",\"cycle\":";
    append_plain(out, row[1]);
    out += ",\"events\":";
    append_integer(out, row[2]);
    out += ",\"drive\":{\"amplitude\":";
    append_number(out, row[3]);
    out += ",\"frequency\":";
    append_number(out, row[4]);
    out += "},\"r\":";
    append_number(out, row[5]);
  } else {
    out += ",\"cycle\":";
    append_number(out, row[0]);
    out += ",\"R_MF\":";
    append_number(out, row[1]);
    out += ",\"r\":";
    append_number(out, row[2]);
  }
  out += ",\"compartments\":[";
  const bool edmd = layout.model == SessionModel::kEdmd;
  for (int a = 0; a < K; ++a) {
    if (a) out += ',';
    out += "{\"counts\":";
    append_block(out, counts + a * S, S, edmd);
    out += edmd ? ",\"kinetic\":" : ",\"temperature\":";
    append_block(out, energy + a * S, S, false);
    out += '}';
  }
  out += ']';
  if (edmd) {
    out += ",\"kinetic_total\":";
    append_number(out, energy[K * S]);
    out += ",\"potential_total\":";
    append_number(out, energy[K * S + 1]);
  }
  out += '}';
}

std::string csv_header(const SeriesLayout& layout) {
  std::string line = "seq";
  for (const std::string& c : layout.columns()) line += "," + c;
  line += '\n';
  return line;
}

void append_sample_csv(std::string& out, const SeriesLayout& layout, std::uint64_t seq,
                       const double* row) {
  append_uint(out, seq);
  const int width = layout.width();
  const bool edmd = layout.model == SessionModel::kEdmd;
  const int ks = layout.compartments * layout.species_count();
  for (int i = 0; i < width; ++i) {
    out += ',';
    const bool integral =
        edmd && (i == 2 || (i >= layout.counts_offset() && i < layout.counts_offset() + ks));
    if (!std::isfinite(row[i])) continue;  // an empty CSV cell
    if (edmd && i == 1) {
      append_plain(out, row[i]);  // the cycle: 100000, not 1e+05
    } else {
      integral ? append_integer(out, row[i]) : append_number(out, row[i]);
    }
  }
  out += '\n';
}

}  // namespace gran
