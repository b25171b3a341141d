// gransim reproduce's figures: see server/cli/reproduce/reproduce_figures.h.
#include "server/cli/reproduce/reproduce_figures.h"

#include <algorithm>
#include <cmath>

#include "core/analysis/velocity_fit.h"
#include "server/cli/reproduce/plots.h"

namespace gran {

namespace {

namespace fs = std::filesystem;

constexpr const char* kLightColour = kSpeciesColours[0];
constexpr const char* kHeavyColour = kSpeciesColours[1];
constexpr std::size_t kMaxLinePoints = 6000;

FigureOut draw(const Figure& f, const fs::path& dir, const std::string& stem) {
  return draw_figure_out(f, dir, stem);
}

PlotSeries line(const std::string& title, std::vector<double> x, std::vector<double> y,
                const std::string& colour, int dash = 0) {
  PlotSeries s;
  s.title = title;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = colour;
  s.dash = dash;
  return s;
}

PlotSeries points(const std::string& title, std::vector<double> x, std::vector<double> y,
                  const std::string& colour, int point) {
  PlotSeries s = line(title, std::move(x), std::move(y), colour);
  s.style = PlotStyle::kPoints;
  s.point = point;
  return s;
}

// N1, N2 in the left compartment against cycles, decimated to an envelope.
PlotPanel occupation_panel(const EdResult& r, const std::string& title) {
  PlotPanel p;
  p.title = title;
  p.xlabel = "t / T";
  p.ylabel = "grains in the left compartment";
  const OccupationSeries& s = r.series;
  if (s.size() == 0 || s.compartments != 2 || s.species < 2) return p;
  std::vector<double> n1(s.size()), n2(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    n1[i] = s.count(i, 0, 0);
    n2[i] = s.count(i, 0, 1);
  }
  const std::vector<double>& t = s.cycle.empty() ? s.t : s.cycle;
  std::vector<double> x1, y1, x2, y2;
  decimate_envelope(t, n1, kMaxLinePoints, x1, y1);
  decimate_envelope(t, n2, kMaxLinePoints, x2, y2);
  p.series.push_back(line("N_1 (light)", x1, y1, kLightColour));
  p.series.push_back(line("N_2 (heavy)", x2, y2, kHeavyColour, 2));
  const double n_light = s.count(0, 0, 0) + s.count(0, 1, 0);
  p.yrange = std::make_pair(0.0, n_light * 1.05);
  p.key = "top right horizontal";
  return p;
}

std::string panel_title(const EdResult& r) {
  std::string t = plot_literal(r.spec.stem) + ": R = " + significant(r.R, 3);
  if (r.regime_ok) t += ", " + std::string(to_string(r.regime.regime));
  return t;
}

}  // namespace

FigureOut draw_figure_out(const Figure& f, const fs::path& dir, const std::string& stem) {
  FigureOut out;
  try {
    out.why = draw_figure(f, dir, stem);
  } catch (const std::exception& e) {
    out.why = e.what();
  }
  if (out.why.empty()) out.png = stem + ".png";
  return out;
}

FigureOut figure_occupation(const std::string& stem, const std::string& title,
                            const std::vector<const EdResult*>& runs, const fs::path& dir) {
  Figure f;
  f.title = title;
  f.cols = runs.size() >= 2 ? 2 : 1;
  f.rows = static_cast<int>((runs.size() + 1) / 2);
  f.width = 1400;
  f.height = 420 * std::max(1, f.rows) + 60;
  for (const EdResult* r : runs) f.panels.push_back(occupation_panel(*r, panel_title(*r)));
  return draw(f, dir, stem);
}

FigureOut figure_distribu(const EdResult& r, const fs::path& dir) {
  Figure f;
  const double sigma = r.config.mean_diameter();  // as for R
  f.title = "distribu (Lx = " + significant(r.config.box.width / sigma, 3) +
            " sigma, A = " + significant(r.config.drive.amplitude / sigma, 3) + " sigma, " +
            to_string(r.config.drive.waveform) + ", drive.scale " +
            significant(r.config.drive.scale, 3) + ")";
  f.cols = 2;
  f.width = 1400;
  f.height = 520;
  f.panels.push_back(occupation_panel(r, "A: occupation numbers"));
  PlotPanel b;
  b.title = "B: centre of mass, x";
  b.xlabel = "x_{cm} / L_x";
  b.ylabel = "probability density";
  b.key = "off";
  if (r.has_distribu && !r.distribu.com.counts.empty()) {
    const Histogram& h = r.distribu.com;
    double n = 0.0;
    for (double c : h.counts) n += c;
    const double w = (h.hi - h.lo) / static_cast<double>(h.counts.size());
    std::vector<double> x, y;
    for (std::size_t i = 0; i < h.counts.size(); ++i) {
      x.push_back((h.lo + (static_cast<double>(i) + 0.5) * w) / (h.hi - h.lo));
      y.push_back(n > 0 ? h.counts[i] / (n * w / (h.hi - h.lo)) : 0.0);
    }
    PlotSeries s = line("", x, y, "#333333");
    s.style = PlotStyle::kSteps;
    b.series.push_back(s);
    b.xrange = std::make_pair(0.0, 1.0);
  }
  f.panels.push_back(b);
  return draw(f, dir, "fig_distribu");
}

FigureOut figure_residence(const EdResult& r, const fs::path& dir) {
  if (!r.has_distribu) return {"", "no distribu measures"};
  const DistribuResult& d = r.distribu;
  Figure f;
  f.title = "figresidence: residence times of the hardened N_2 (80 % of the heavy grains)";
  f.cols = 2;
  f.width = 1400;
  f.height = 520;
  PlotPanel h;
  h.title = std::to_string(d.residence.times.size()) + " complete times, ML mean " +
            significant(d.residence.fit.mean, 3) + " T (paper: about " + paper_residence_text() + " T)";
  h.xlabel = "tau / T";
  h.ylabel = "count";
  if (d.residence.times.size() >= 2) {
    const Histogram hist = residence_histogram(d.residence.times, 12);
    const std::vector<double> e = exponential_expected_counts(
        hist, static_cast<double>(d.residence.times.size()), d.residence.fit.mean);
    const double w = (hist.hi - hist.lo) / static_cast<double>(hist.counts.size());
    std::vector<double> x, y, ye;
    for (std::size_t i = 0; i < hist.counts.size(); ++i) {
      x.push_back(hist.lo + (static_cast<double>(i) + 0.5) * w);
      y.push_back(hist.counts[i]);
      ye.push_back(e[i]);
    }
    PlotSeries bars = line("measured", x, y, "#555555");
    bars.style = PlotStyle::kBoxes;
    h.series.push_back(bars);
    h.series.push_back(line("exponential fit", x, ye, "#000000", 2));
    h.commands.push_back("set boxwidth " + significant(0.9 * w, 6));
    h.yrange = std::make_pair(0.0, std::max(*std::max_element(y.begin(), y.end()),
                                            *std::max_element(ye.begin(), ye.end())) * 1.15);
  }
  f.panels.push_back(h);
  PlotPanel s;
  s.title = "inset: power spectrum P(f)";
  s.xlabel = "f (1 / T)";
  s.ylabel = "P(f)";
  s.logx = s.logy = true;
  if (d.spectrum.ok) {
    std::vector<double> f1(d.spectrum.hardened.f.begin() + 1, d.spectrum.hardened.f.end());
    auto tail = [](const std::vector<double>& v) { return std::vector<double>(v.begin() + 1, v.end()); };
    s.series.push_back(line("hardened N_2", f1, tail(d.spectrum.hardened.psd), "#000000"));
    s.series.push_back(line("synthetic dichotomic", f1, tail(d.spectrum.synthetic.psd), "#1f77b4", 2));
    s.series.push_back(line("telegraph, exact", f1, tail(d.spectrum.lorentzian), "#999999", 3));
  } else {
    s.title += " (" + d.spectrum.why + ")";
  }
  f.panels.push_back(s);
  return draw(f, dir, "fig_residence");
}

FigureOut figure_velocities(const EdResult& r, const fs::path& dir) {
  if (!r.has_distribu) return {"", "no distribu measures"};
  const VelocityMeasures& v = r.distribu.velocities;
  Figure f;
  f.width = 1100;
  f.height = 750;
  PlotPanel p;
  p.title = "figpdv: v_x^{rms} P(v_x) against v_x / v_x^{rms} (open: empty, filled: full)";
  p.xlabel = "u = v_x / v_x^{rms}";
  p.ylabel = "f(u)";
  p.logy = true;
  p.xrange = std::make_pair(-5.0, 5.0);
  p.yrange = std::make_pair(1e-5, 1.0);
  const char* name[2][2] = {{"full, light", "full, heavy"}, {"empty, light", "empty, heavy"}};
  const int pt[2][2] = {{7, 5}, {6, 4}};  // filled circle/square, open circle/square
  const char* col[2] = {kLightColour, kHeavyColour};
  for (int side = 0; side < 2; ++side) {
    for (int mu = 0; mu < 2; ++mu) {
      const VelocityStats& s = v.side[side][mu];
      std::vector<double> x, y;
      for (std::size_t i = 0; i < s.distribution.u.size(); ++i) {
        if (s.distribution.density[i] <= 0.0) continue;
        x.push_back(s.distribution.u[i]);
        y.push_back(s.distribution.density[i]);
      }
      p.series.push_back(points(std::string(name[side][mu]) + " (v^{rms} " +
                                    significant(s.v_rms, 3) + " cm/s)",
                                x, y, col[mu], pt[side][mu]));
    }
  }
  auto law_curve = [](const VelocityLaw& law) {
    std::vector<double> x, y;
    for (int i = -250; i <= 250; ++i) {
      const double u = i / 50.0;
      x.push_back(u);
      y.push_back(law(u));
    }
    return std::make_pair(x, y);
  };
  auto add_law = [&](const std::string& title, const VelocityLaw& law, const std::string& colour,
                     int dash) {
    auto [x, y] = law_curve(law);
    p.series.push_back(line(title, x, y, colour, dash));
  };
  if (v.full_both.fitted) add_law("fit, full", v.full_both.fit.law, "#000000", 1);
  if (v.side[kEmpty][0].fitted) add_law("fit, empty light", v.side[kEmpty][0].fit.law, kLightColour, 1);
  if (v.side[kEmpty][1].fitted) add_law("fit, empty heavy", v.side[kEmpty][1].fit.law, kHeavyColour, 1);
  add_law("paper, full", PaperVelocities{}.full_both, "#000000", 4);
  std::vector<double> gx, gy;
  for (int i = -250; i <= 250; ++i) {
    const double u = i / 50.0;
    gx.push_back(u);
    gy.push_back(std::exp(-0.5 * u * u) / std::sqrt(2.0 * M_PI));
  }
  p.series.push_back(line("Gaussian", gx, gy, "#888888", 3));
  p.key = "bottom center";
  f.panels.push_back(p);
  return draw(f, dir, "fig_velocities");
}

FigureOut figure_profiles(const EdResult& r, const EdResult* ref, const fs::path& dir) {
  if (!r.has_distribu || r.distribu.full_profiles.mean.z.empty())
    return {"", "no full-compartment profiles"};
  const ProfileEstimate& e = r.distribu.full_profiles;
  const ProfileEstimate reference =
      ref != nullptr ? ref->reference_profiles.estimate() : ProfileEstimate{};
  Figure f;
  f.title = "figprofili: full compartment (points, 1 s.e. over " + std::to_string(e.blocks) +
            " time blocks), single-compartment reference (dashed); bins under " +
            significant(e.min_passages) + " passages dropped";
  f.cols = 2;
  f.width = 1400;
  f.height = 560;
  const double h = r.config.barrier.height;
  PlotPanel n, T;
  n.title = "density";
  n.xlabel = "z (cm)";
  n.ylabel = "n(z) (cm^{-2})";
  n.logy = true;
  T.title = "granular temperature <m v^2/2>";
  T.xlabel = "z (cm)";
  T.ylabel = "T(z) (erg)";
  T.logy = true;
  const char* sp[2] = {"light", "heavy"};
  const char* col[2] = {kLightColour, kHeavyColour};
  // The kept bins (finite and > 0, for the log axis), with their errors.
  auto kept = [](const std::vector<double>& z, const std::vector<double>& y,
                 const std::vector<double>* err, const std::string& title, const char* colour) {
    PlotSeries s;
    s.title = title;
    s.color = colour;
    s.style = err ? PlotStyle::kErrorBars : PlotStyle::kLines;
    for (std::size_t b = 0; b < z.size(); ++b) {
      if (!(std::isfinite(y[b]) && y[b] > 0.0)) continue;
      s.x.push_back(z[b]);
      s.y.push_back(y[b]);
      if (err) s.yerr.push_back(std::isfinite((*err)[b]) ? (*err)[b] : 0.0);
    }
    return s;
  };
  for (int mu = 0; mu < 2; ++mu) {
    n.series.push_back(kept(e.mean.z, e.mean.density[mu], &e.density_error[mu], sp[mu], col[mu]));
    T.series.push_back(
        kept(e.mean.z, e.mean.temperature[mu], &e.temperature_error[mu], sp[mu], col[mu]));
    if (reference.mean.z.size() == e.mean.z.size() && reference.mean.density.size() > 1) {
      PlotSeries rn = kept(reference.mean.z, reference.mean.density[mu], nullptr,
                           std::string(sp[mu]) + ", reference", col[mu]);
      PlotSeries rt = kept(reference.mean.z, reference.mean.temperature[mu], nullptr,
                           std::string(sp[mu]) + ", reference", col[mu]);
      rn.dash = rt.dash = 2;
      n.series.push_back(rn);
      T.series.push_back(rt);
    }
  }
  const std::string barrier = "set arrow from " + significant(h, 6) +
                              ", graph 0 to " + significant(h, 6) +
                              ", graph 1 nohead dt 3 lc rgb '#777777'";
  n.commands.push_back(barrier);
  T.commands.push_back(barrier);
  n.xrange = T.xrange = std::make_pair(std::min(0.0, e.mean.z.front()), e.mean.z.back());
  n.commands.push_back("set label 'barrier top' at " + significant(h, 6) + ", graph 0.95 offset 0.5,0");
  T.key = "bottom right";  // T rises with height: the top right holds data
  f.panels.push_back(n);
  f.panels.push_back(T);
  return draw(f, dir, "fig_profiles");
}

FigureOut figure_energy(const EdResult& r, const fs::path& dir) {
  if (!r.has_distribu || r.distribu.energy.bins.empty()) return {"", "no full windows"};
  const EnergyClaims& e = r.distribu.energy;
  Figure f;
  f.title = "figdeltaE: average energy change per collision in the full compartment";
  f.cols = 2;
  f.width = 1400;
  f.height = 540;
  PlotPanel a, b;
  a.title = "eq. f21, mu = reduced mass, like pairs per participant (the default)";
  a.xlabel = "Ñ (light grains in the full compartment)";  // gnuplot reads ~ as an overprint
  a.ylabel = "Delta K (erg)";
  b.title = "eq. f21 read literally: mu = mass fraction, M per collision";
  b.xlabel = a.xlabel;
  b.ylabel = "Delta K (cm^2/s^2)";
  const KTReading literal{KTMu::kMassFraction, KTCount::kPerCollision};
  std::vector<double> n, k1, k2, l1, l2;
  for (const KTBin& bin : e.bins) {
    if (bin.samples < 10 || bin.light <= 0) continue;  // the claims' bins
    n.push_back(bin.light);
    k1.push_back(bin.balance().dK1);
    k2.push_back(bin.balance().dK2);
    l1.push_back(bin.balance(literal).dK1);
    l2.push_back(bin.balance(literal).dK2);
  }
  a.series.push_back(points("Delta K_1 (light)", n, k1, kLightColour, 6));
  a.series.push_back(points("Delta K_2 (heavy)", n, k2, kHeavyColour, 4));
  a.commands.push_back("set xzeroaxis lt -1");
  b.series.push_back(points("Delta K_1 (light)", n, l1, kLightColour, 6));
  b.series.push_back(points("Delta K_2 (heavy)", n, l2, kHeavyColour, 4));
  b.commands.push_back("set xzeroaxis lt -1");
  f.panels.push_back(a);
  f.panels.push_back(b);
  return draw(f, dir, "fig_deltaE");
}

FigureOut figure_mean_field(const std::vector<const MfResult*>& runs, const fs::path& dir) {
  Figure f;
  f.title = plot_literal("mft_solut") + ": mean-field occupation numbers, left compartment";
  f.cols = 2;
  f.rows = static_cast<int>((runs.size() + 1) / 2);
  f.width = 1400;
  f.height = 420 * std::max(1, f.rows) + 60;
  for (const MfResult* m : runs) {
    PlotPanel p;
    p.title =
        plot_literal(m->spec.stem) + ": R_{MF} = " + significant(m->R_MF, 3) + ", " + m->regime;
    p.xlabel = "t / tau_s";
    p.ylabel = "n_{left}";
    if (m->species >= 2 && !m->rows.empty()) {
      std::vector<double> t, n1, n2;
      for (const std::vector<double>& row : m->rows) {
        t.push_back(row[0]);
        n1.push_back(row[1]);
        n2.push_back(row[2]);
      }
      std::vector<double> x1, y1, x2, y2;
      decimate_envelope(t, n1, kMaxLinePoints, x1, y1);
      decimate_envelope(t, n2, kMaxLinePoints, x2, y2);
      p.series.push_back(line("n_1 (light)", x1, y1, kLightColour));
      p.series.push_back(line("n_2 (heavy)", x2, y2, kHeavyColour, 2));
    }
    f.panels.push_back(p);
  }
  return draw(f, dir, "fig_mft_solut");
}

PlotPanel mean_field_phase_panel(const PhaseDiagram& d, const std::string& title,
                                 bool mass_ratio_axis) {
  PlotPanel p;
  p.title = title;
  p.xlabel = mass_ratio_axis ? "m_2 / m_1" : "N_2 / N";
  p.ylabel = "R_{MF}";
  p.logy = true;
  const char* labels[3] = {"symmetric", "oscillating", "asymmetric"};
  const char* colours[3] = {"#4daf4a", "#ff7f00", "#377eb8"};
  for (int k = 0; k < 3; ++k) {
    std::vector<double> x, y;
    for (const GridPoint& g : d.grid) {
      const int c = g.regime == Regime::kSymmetric ? 0 : g.regime == Regime::kOscillating ? 1 : 2;
      if (c == k) x.push_back(g.x), y.push_back(g.R);
    }
    if (!x.empty()) p.series.push_back(points(labels[k], x, y, colours[k], 5));
  }
  std::vector<double> tx, ty;
  for (const TransitionPoint& t : d.transitions) tx.push_back(t.x), ty.push_back(t.R);
  if (!tx.empty()) p.series.push_back(points("transitions (bisected)", tx, ty, "#000000", 1));
  p.key = "outside right top";
  return p;
}

FigureOut figure_phase(const PhaseResult& ph, const fs::path& dir) {
  if (!ph.error.empty() || ph.diagram.grid.empty()) return {"", "no phase diagram"};
  Figure f;
  f.width = 1000;
  f.height = 760;
  f.panels.push_back(mean_field_phase_panel(
      ph.diagram,
      ph.name + " (mean field): regimes on a " + std::to_string(ph.nx) + " x " +
          std::to_string(ph.ny) + " grid",
      ph.mass_ratio_axis));
  return draw(f, dir, "fig_" + ph.name);
}

FigureOut figure_fidelity_study(const FidelityStudyResult& study, const fs::path& dir) {
  Figure f;
  f.cols = 2;
  f.width = 1500;
  f.height = 650;
  const char* colours[4] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  PlotPanel c;
  c.title =
      "Calibration: figpdv's four v_x^{rms}, sum of squared log ratios (distribu at 0.8 sigma)";
  c.xlabel = "distribu's drive.scale d";
  c.ylabel = "sum_k ln^2(v_k / v_k paper)";
  c.logx = true;
  c.logy = true;
  for (std::size_t k = 0; k < study.calibrations.size(); ++k) {
    const FamilyCalibration& cal = study.calibrations[k];
    std::vector<double> x, y;
    for (const CalibrationPoint& p : cal.points) {
      const double j = calibration_cost(p, PaperVelocities{}.speeds());
      if (std::isfinite(j) && j > 0.0) x.push_back(p.scale), y.push_back(j);
    }
    PlotSeries s = line(plot_literal(family_name(cal.family)), x, y, colours[k % 4]);
    s.style = PlotStyle::kLinesPoints;
    c.series.push_back(s);
    if (std::isfinite(cal.cost) && cal.cost > 0.0)
      c.series.push_back(points("", {cal.fit.scale}, {cal.cost}, colours[k % 4], 3));
  }
  c.commands.push_back("set format x '%g'");
  f.panels.push_back(c);
  PlotPanel p;
  p.title = "Sensitivity: scorecard against drive.scale (lines: scan seeds; stars: held-out seeds)";
  p.xlabel = "drive.scale (the base's half stroke / the printed A)";
  p.ylabel = "scored items passed";
  p.logx = true;
  p.yrange = std::make_pair(0.0, 11.5);
  for (std::size_t k = 0; k < study.calibrations.size(); ++k) {
    const StudyFamily& fam = study.calibrations[k].family;
    for (bool conjecture : {false, true}) {
      std::vector<double> x, y;
      for (const ScoredModel& m : study.scan) {
        if (family_name(m.model.family) != family_name(fam) ||
            m.model.distribu_conjecture != conjecture)
          continue;
        x.push_back(m.model.scale);
        y.push_back(m.score);
      }
      if (x.empty()) continue;
      PlotSeries s = line(
          plot_literal(family_name(fam)) + ", distribu " + (conjecture ? "0.4" : "0.8") + " sigma",
          x, y, colours[k % 4], conjecture ? 2 : 0);
      s.style = PlotStyle::kLinesPoints;
      s.point = conjecture ? 6 : 7;
      p.series.push_back(s);
    }
  }
  bool first = true;
  for (const ScoredModel& m : study.validation) {
    if (m.model.null_baseline) continue;
    p.series.push_back(points(first ? "validation at the calibrated scale" : "", {m.model.scale},
                              {double(m.score)}, "#000000", 3));
    first = false;
  }
  p.commands.push_back("set format x '%g'");
  p.key = "top right";
  f.panels.push_back(p);
  return draw(f, dir, "fig_fidelity_study");
}

}  // namespace gran
