// gransim reproduce --write-claims: see server/cli/reproduce/reproduce_claims.h.
#include "server/cli/reproduce/reproduce_claims.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "core/util/format.h"

namespace gran {

namespace {
const PaperVelocities kPaper;  // figpdv (core/analysis/paper_numbers.h)


using ojson = nlohmann::ordered_json;
namespace fs = std::filesystem;

ojson claim(const std::string& what, const std::string& ours, const std::string& measured) {
  return {{"claim", what}, {"ours", ours}, {"measured", measured}};
}

std::string yes_no(bool b) { return b ? "yes" : "no"; }

const ScoreItem* item(const std::vector<ScoreItem>& items, int number) {
  for (const ScoreItem& i : items)
    if (i.number == number) return &i;
  return nullptr;
}

std::string seeds_pooled(const ScorecardInput& in) {
  return " (" + std::to_string(in.distribu_seeds) + " seeds pooled)";
}

// Runs a command and returns its first line of output ("" on failure).
std::string first_line(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(command.c_str(), "r"), pclose);
  if (!p) return "";
  std::array<char, 256> buf{};
  std::string out;
  if (fgets(buf.data(), buf.size(), p.get())) out = buf.data();
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::map<std::string, ojson> preset_claims(const ScorecardInput& in,
                                           const std::vector<ScoreItem>& items,
                                           const ScoreRules& rules) {
  std::map<std::string, ojson> out;
  auto add = [&](const std::string& preset, const ojson& c) {
    if (!out.count(preset)) out[preset] = ojson::array();
    out[preset].push_back(c);
  };
  static const std::vector<PanelFeatures> none;
  auto seeds_of = [&](const std::string& name) -> const std::vector<PanelFeatures>& {
    const auto it = in.panels.find(name);
    return it == in.panels.end() ? none : it->second;
  };
  for (const PanelClaim& c : panel_claims()) {
    const std::vector<PanelFeatures>& seeds = seeds_of(c.preset);
    if (seeds.empty()) continue;
    const PanelVerdict v = judge_panel(c, seeds, rules);
    add(c.preset, claim(c.claim, yes_no(v.holds), v.measured));
  }
  // Light first, heavy following: judged where the paper tells it
  // (panels4-freq-C), reported for panels4-C.
  auto lead_text = [](const LightFirst& l) {
    return "the light grains crossed first at " + std::to_string(l.light_first) + " of " +
           std::to_string(l.switches) + " heavy switches";
  };
  if (!seeds_of("panels4-freq-C").empty()) {
    const LightFirst l = pooled_light_first(seeds_of("panels4-freq-C"));
    add("panels4-freq-C", claim("light grains leave first, heavy follow",
                                yes_no(light_first_holds(l, rules)), lead_text(l)));
  }
  if (!seeds_of("panels4-C").empty()) {
    add("panels4-C",
        claim("light grains first, heavy following (the paper tells it for panels4-freq C)",
              "not judged", lead_text(pooled_light_first(seeds_of("panels4-C")))));
  }
  if (!in.has_distribu) return out;
  const std::string pooled = seeds_pooled(in);
  const ResidenceStats& r = in.residence;
  if (const ScoreItem* i = item(items, 7)) {
    add("distribu", claim("plateaus of thousands of cycles, double-peaked centre of mass",
                          yes_no(i->pass),
                          std::to_string(r.times.size()) + " complete residence times, median " +
                              significant(r.median, 3) + " cycles; the centre of mass " +
                              (in.centre_of_mass.double_peaked ? "double-peaked" : "not double-peaked") +
                              pooled));
  }
  if (const ScoreItem* i = item(items, 8)) {
    const bool holds = r.fit.ci_lo <= rules.residence_paper && rules.residence_paper <= r.fit.ci_hi;
    add("distribu",
        claim("mean residence time about " + paper_residence_text() + " T, exponential",
              yes_no(i->pass),
              significant(r.fit.mean, 3) + " T (95 % CI " + significant(r.fit.ci_lo, 2) + "-" +
                  significant(r.fit.ci_hi, 2) + ", " + (holds ? "holding " : "excluding ") +
                  paper_residence_text(rules.residence_paper) + "; a factor " +
                  significant(rules.residence_factor) + " is allowed), cv " + significant(r.fit.cv, 2) +
                  ", chi-square p " + significant(r.gof_p, 2) + pooled));
  }
  if (item(items, 9)) {
    const VelocityMeasures& v = in.velocities;
    add("distribu",
        claim("v_x^rms " + significant(kPaper.rms[kFull][0], 3) + " / " +
                  significant(kPaper.rms[kFull][1], 3) + " cm/s (full), " +
                  significant(kPaper.rms[kEmpty][0], 3) + " / " +
                  significant(kPaper.rms[kEmpty][1], 3) + " (empty), light / heavy",
              "calibration target",
              significant(v.side[kFull][0].v_rms, 3) + " / " + significant(v.side[kFull][1].v_rms, 3) +
                  " (full), " + significant(v.side[kEmpty][0].v_rms, 3) + " / " +
                  significant(v.side[kEmpty][1].v_rms, 3) +
                  " (empty): the drive's scale was fitted to these four, so they are not a test" +
                  pooled));
  }
  if (const ScoreItem* i = item(items, 10)) {
    add("distribu", claim("velocity distributions: the fits A, beta, lambda", yes_no(i->pass), i->measured));
  }
  const ProfileClaims& p = in.profiles;
  if (p.temperature_base.size() == 2 && p.temperature_above.size() == 2) {
    add("distribu", claim("heavy hotter near the base", yes_no(p.heavy_hotter_near_base()),
                          significant(p.temperature_base[1], 3) + " vs " +
                              significant(p.temperature_base[0], 3) + " erg (z < h/2)" + pooled));
    add("distribu",
        claim("light hotter high up, its temperature decaying more slowly",
              yes_no(p.light_hotter_high_up()),
              significant(p.temperature_above[0], 3) + " vs " + significant(p.temperature_above[1], 3) +
                  " erg above h; d ln T/dz above h " + significant(p.log_slope[0], 2) + " (light), " +
                  significant(p.log_slope[1], 2) + " (heavy) per cm" + pooled));
    add("distribu", claim("light density peak above the heavy one", yes_no(p.light_peak_above_heavy()),
                          significant(p.density_peak_z[0], 2) + " against " +
                              significant(p.density_peak_z[1], 2) + " cm" + pooled));
    if (p.density_ratio_above.size() == 2) {
      add("distribu",
          claim("the single-compartment reference lower high up", yes_no(p.reference_lower_high_up()),
                "full / reference above h: n " + significant(p.density_ratio_above[0], 2) + " / " +
                    significant(p.density_ratio_above[1], 2) + ", T " +
                    significant(p.temperature_ratio_above[0], 2) + " / " +
                    significant(p.temperature_ratio_above[1], 2) + " (light / heavy)" + pooled));
    }
  }
  if (const ScoreItem* i = item(items, 12)) {
    const EnergyClaims& e = in.energy;
    const KTReading literal{KTMu::kMassFraction, KTCount::kPerCollision};
    add("distribu",
        claim("dK1 > 0, growing as N~ falls", yes_no(i->pass),
              "dK1 > 0 in " + std::to_string(e.positive()) + " of " + std::to_string(e.qualifying) +
                  " N~ bins, rank correlation " + significant(e.spearman(), 2) +
                  " (eq. f21 with the reduced mass); read literally: " +
                  std::to_string(e.positive(literal)) + " of " + std::to_string(e.qualifying) + pooled));
  }
  return out;
}

std::string paper_mean_field_regime(const std::string& stem) {
  if (stem == "mft_solut-A") return "symmetric";
  if (stem == "mft_solut-B" || stem == "mft_solut-C") return "oscillating";
  if (stem == "mft_solut-D") return "asymmetric";
  return "";
}

void add_mean_field_claims(std::map<std::string, ojson>& claims, const std::vector<MfResult>& panels,
                           const std::vector<PhaseResult>& phases) {
  auto add = [&](const std::string& preset, const ojson& c) {
    if (!claims.count(preset)) claims[preset] = ojson::array();
    claims[preset].push_back(c);
  };
  double period_b = std::nan("");
  for (const MfResult& m : panels)
    if (m.spec.stem == "mft_solut-B" && m.error.empty() && m.regime == "oscillating") period_b = m.period;
  for (const MfResult& m : panels) {
    const std::string want = paper_mean_field_regime(m.spec.stem);
    if (want.empty() || !m.error.empty() || m.spec.figure != "mft_solut") continue;
    std::string measured = m.regime + (m.converged ? "" : " (not converged)") + " at R_MF " +
                           significant(m.R_MF, 3);
    if (m.regime == "oscillating")
      measured += ", period " + significant(m.period, 3) + " tau_s, amplitude " + significant(m.amplitude, 2);
    add(m.spec.preset, claim(m.paper.empty() ? want : m.paper, yes_no(m.regime == want), measured));
    if (m.spec.stem == "mft_solut-C" && m.regime == "oscillating") {
      add(m.spec.preset, claim("a longer period than panel B", yes_no(m.period > period_b),
                               significant(m.period, 3) + " against " + significant(period_b, 3) +
                                   " tau_s"));
    }
  }
  for (const PhaseResult& p : phases) {
    if (!p.error.empty()) continue;
    bool agrees = !p.verdicts.empty();
    std::string measured;
    for (const std::string& v : p.verdicts) agrees = agrees && v.rfind("agrees", 0) == 0;
    for (const std::string& s : p.statements) measured += (measured.empty() ? "" : "; ") + s;
    measured += " on a " + std::to_string(p.nx) + " x " + std::to_string(p.ny) + " grid";
    add(p.name, claim(p.paper, yes_no(agrees), measured));
  }
}

std::string source_commit(const fs::path& dir) {
  const std::string d = shell_quote(dir.string());
  const std::string commit = first_line("git -C " + d + " rev-parse --short=12 HEAD 2>/dev/null");
  if (commit.empty()) return "unknown";
  const std::string dirty =
      first_line("git -C " + d + " status --porcelain --untracked-files=no 2>/dev/null");
  return dirty.empty() ? commit : commit + "+dirty";
}

void write_claims(const std::map<std::string, ojson>& claims, const ClaimsSource& source,
                  const fs::path& presets_dir, const fs::path& out) {
  ojson all = ojson::object();
  for (const auto& [preset, list] : claims) {
    ojson by = {{"command", source.command}, {"commit", source.commit}, {"seeds", source.seeds}};
    if (const auto it = source.drives.find(preset); it != source.drives.end())
      by["drive"] = ojson(it->second);
    ojson entries = ojson::array();
    for (ojson c : list) {
      c["measured_by"] = by;
      entries.push_back(c);
    }
    all[preset] = entries;
    const fs::path file = presets_dir / (preset + ".json");
    std::ifstream in(file);
    if (!in) throw std::runtime_error("--write-claims: cannot read " + file.string());
    std::stringstream text;
    text << in.rdbuf();
    ojson doc = ojson::parse(text.str());
    doc["reproduces"] = entries;
    repro_write_text(file, doc.dump(2) + "\n");
  }
  repro_write_text(out / "claims.json", all.dump(2) + "\n");
  // The same as a table, for docs/reproduction.md.
  std::ostringstream md;
  md << "<!-- Written by `" << source.command << "` at commit " << source.commit
     << " (DIR/claims.md). -->\n| preset | the paper's claim | ours | measured |\n| --- | --- | --- | --- |\n";
  for (const auto& [preset, list] : claims) {
    for (const ojson& c : list) {
      md << "| " << preset << " | " << c["claim"].get<std::string>() << " | "
         << c["ours"].get<std::string>() << " | " << c["measured"].get<std::string>() << " |\n";
    }
  }
  repro_write_text(out / "claims.md", md.str());
}

}  // namespace gran
