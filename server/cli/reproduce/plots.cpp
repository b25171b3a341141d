#include "server/cli/reproduce/plots.h"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace gran {

namespace {

// A string as a gnuplot double-quoted literal.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// A string as one POSIX shell word.
std::string shell_quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool third_column(PlotStyle style) {
  return style == PlotStyle::kErrorBars || style == PlotStyle::kCircles;
}

std::string style_of(const PlotSeries& s) {
  std::ostringstream o;
  switch (s.style) {
    case PlotStyle::kLines: o << "with lines"; break;
    case PlotStyle::kPoints: o << "with points pt " << s.point << " ps 1"; break;
    case PlotStyle::kLinesPoints: o << "with linespoints pt " << s.point << " ps 1"; break;
    case PlotStyle::kSteps: o << "with steps"; break;
    case PlotStyle::kBoxes: o << "with boxes fs transparent solid 0.35 border"; break;
    case PlotStyle::kErrorBars: o << "with yerrorbars pt " << s.point << " ps 0.8"; break;
    case PlotStyle::kCircles: o << "with circles fs solid 1.0 noborder"; break;
  }
  o << " lw " << s.width;
  if (!s.color.empty()) o << " lc rgb " << quoted(s.color);
  if (s.dash > 0) o << " dt " << s.dash;
  o << (s.title.empty() ? " notitle" : " title " + quoted(s.title));
  return o.str();
}

}  // namespace

std::string plot_literal(const std::string& text) {
  std::string out;
  for (char c : text) {
    // One backslash reaches gnuplot's enhanced-text parser; quoted() doubles it.
    if (c == '_' || c == '^' || c == '{' || c == '}' || c == '@' || c == '&' || c == '~')
      out += '\\';
    out += c;
  }
  return out;
}

bool gnuplot_available() {
  static std::once_flag once;
  static bool found = false;
  std::call_once(once, [] { found = std::system("command -v gnuplot >/dev/null 2>&1") == 0; });
  return found;
}

std::string gnuplot_script(const Figure& f, const std::string& png) {
  std::ostringstream g;
  g.precision(9);
  g << "# Drawn by granserve (server/cli/reproduce/plots.cpp); edit and redraw with: gnuplot THIS_FILE\n";
  g << "set terminal pngcairo size " << f.width << "," << f.height
    << " enhanced font 'DejaVu Sans,11'\n";
  g << "set output " << quoted(png) << "\n";
  g << "set encoding utf8\nset minussign\nset grid lc rgb '#dddddd'\nset border lw 1.2\n";
  // Data first: one datablock per series.
  for (std::size_t p = 0; p < f.panels.size(); ++p) {
    for (std::size_t k = 0; k < f.panels[p].series.size(); ++k) {
      const PlotSeries& s = f.panels[p].series[k];
      g << "$D" << p << "_" << k << " << EOD\n";
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          g << "\n";  // a gap in the line
          continue;
        }
        g << s.x[i] << ' ' << s.y[i];
        if (third_column(s.style)) g << ' ' << (i < s.yerr.size() ? s.yerr[i] : 0.0);
        g << '\n';
      }
      g << "EOD\n";
    }
  }
  const bool multi = f.rows * f.cols > 1 || !f.title.empty();
  if (multi) {
    g << "set multiplot layout " << f.rows << "," << f.cols;
    if (!f.title.empty()) g << " title " << quoted(f.title) << " font ',13'";
    g << "\n";
  }
  for (std::size_t p = 0; p < f.panels.size(); ++p) {
    const PlotPanel& pn = f.panels[p];
    g << "reset\n" << "set grid lc rgb '#dddddd'\nset minussign\n";
    g << "set title " << quoted(pn.title) << "\n";
    g << "set xlabel " << quoted(pn.xlabel) << "\nset ylabel " << quoted(pn.ylabel) << "\n";
    g << (pn.logx ? "set logscale x\nset format x '10^{%L}'\n" : "unset logscale x\n");
    g << (pn.logy ? "set logscale y\nset format y '10^{%L}'\n" : "unset logscale y\n");
    if (pn.xrange) g << "set xrange [" << pn.xrange->first << ":" << pn.xrange->second << "]\n";
    if (pn.yrange) g << "set yrange [" << pn.yrange->first << ":" << pn.yrange->second << "]\n";
    if (pn.equal_axes) g << "set size ratio -1\n";
    g << (pn.key == "off" ? std::string("unset key\n")
                          : "set key " + pn.key + " opaque box lc rgb '#bbbbbb'\n");
    for (const std::string& c : pn.commands) g << c << "\n";
    if (pn.series.empty()) {
      // Nothing to draw: an empty frame with the panel's note.
      g << "set xrange [0:1]\nset yrange [0:1]\nunset key\n"
        << "set label 1 'no data' at 0.5,0.5 center\nplot NaN notitle\n";
      continue;
    }
    g << "plot ";
    for (std::size_t k = 0; k < pn.series.size(); ++k) {
      if (k) g << ", \\\n     ";
      g << "$D" << p << "_" << k << " using 1:2" << (third_column(pn.series[k].style) ? ":3" : "")
        << " " << style_of(pn.series[k]);
    }
    g << "\n";
  }
  if (multi) g << "unset multiplot\n";
  return g.str();
}

std::string draw_figure(const Figure& figure, const std::filesystem::path& dir,
                        const std::string& stem) {
  const std::filesystem::path gp = dir / (stem + ".gp");
  const std::filesystem::path png = dir / (stem + ".png");
  {
    std::ofstream out(gp);
    if (!out) throw std::runtime_error("cannot open " + gp.string() + " for writing");
    out << gnuplot_script(figure, png.filename().string());
    if (!out) throw std::runtime_error("writing " + gp.string() + " failed");
  }
  if (!gnuplot_available()) {
    return "gnuplot not found (Debian package gnuplot-nox): " + gp.string() + " written, no PNG";
  }
  // Run in DIR so the script's relative output name lands beside it.
  const std::string cmd = "cd " + shell_quoted(dir.string()) + " && gnuplot " +
                          shell_quoted(gp.filename().string()) + " 2>" +
                          shell_quoted(stem + ".gnuplot.log");
  const int rc = std::system(cmd.c_str());
  if (rc != 0 || !std::filesystem::exists(png)) {
    return "gnuplot failed on " + gp.string() + " (exit " +
           std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : rc) + "; see " + stem +
           ".gnuplot.log)";
  }
  std::filesystem::remove(dir / (stem + ".gnuplot.log"));
  return "";
}

void decimate_envelope(const std::vector<double>& x, const std::vector<double>& y,
                       std::size_t max_points, std::vector<double>& xo, std::vector<double>& yo) {
  xo.clear();
  yo.clear();
  const std::size_t n = std::min(x.size(), y.size());
  if (n <= max_points || max_points < 4) {
    xo.assign(x.begin(), x.begin() + static_cast<long>(n));
    yo.assign(y.begin(), y.begin() + static_cast<long>(n));
    return;
  }
  const std::size_t runs = max_points / 2;
  for (std::size_t r = 0; r < runs; ++r) {
    const std::size_t a = r * n / runs, b = (r + 1) * n / runs;
    std::size_t lo = a, hi = a;
    for (std::size_t i = a; i < b; ++i) {
      if (y[i] < y[lo]) lo = i;
      if (y[i] > y[hi]) hi = i;
    }
    const std::size_t first = std::min(lo, hi), second = std::max(lo, hi);
    xo.push_back(x[first]);
    yo.push_back(y[first]);
    if (second != first) {
      xo.push_back(x[second]);
      yo.push_back(y[second]);
    }
  }
}

}  // namespace gran
