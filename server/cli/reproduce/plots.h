// Figures as PNG plots, drawn by gnuplot (Debian's gnuplot-nox, pngcairo).
//
// A figure is written as DIR/STEM.gp, a self-contained gnuplot script with
// its data inline (datablocks), and drawn to DIR/STEM.png by running gnuplot
// on it. The script stays beside the picture, so a reader can restyle a
// figure for a paper or a talk and redraw it with `gnuplot STEM.gp`. Without
// gnuplot on the PATH the script is still written and the PNG is not; the
// caller is told why.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace gran {

/// The species' colours in every figure: light, heavy, then two more.
inline constexpr const char* kSpeciesColours[] = {"#1f5fbf", "#c0392b", "#2ca02c", "#9467bd"};

/// kCircles: filled discs of radius yerr in axis units (a snapshot of the disks).
enum class PlotStyle { kLines, kPoints, kLinesPoints, kSteps, kBoxes, kErrorBars, kCircles };

struct PlotSeries {
  std::string title;  ///< legend entry; empty: none
  std::vector<double> x, y;
  std::vector<double> yerr;  ///< kErrorBars: the error; kCircles: the radius
  PlotStyle style = PlotStyle::kLines;
  std::string color;  ///< e.g. "#1f77b4"; empty: gnuplot's cycle
  int dash = 0;       ///< 0 solid, 1.. gnuplot dash types
  double width = 1.5;
  int point = 7;  ///< gnuplot point type (7 filled circle, 5 filled square, 6/4 open)
};

struct PlotPanel {
  std::string title, xlabel, ylabel;
  bool logx = false, logy = false;
  std::optional<std::pair<double, double>> xrange, yrange;
  std::vector<PlotSeries> series;
  std::vector<std::string> commands;  ///< extra gnuplot lines for this panel (labels, arrows)
  std::string key = "top right";      ///< legend position, or "off"
  bool equal_axes = false;            ///< one unit is as long on x as on y
};

struct Figure {
  std::string title;
  int width = 1200, height = 800;  ///< pixels
  int rows = 1, cols = 1;
  std::vector<PlotPanel> panels;  ///< row-major
};

/// Text that gnuplot's enhanced mode (titles, labels and legends are
/// enhanced text: v_x^{rms}) shows as written: _ ^ { } @ & ~ escaped, so
/// that "velocity_dependent" keeps its underscore.
std::string plot_literal(const std::string& text);

/// Whether gnuplot can be run (looked up once).
bool gnuplot_available();

/// The gnuplot script that draws `figure` to `png` (data inline).
std::string gnuplot_script(const Figure& figure, const std::string& png);

/// Writes DIR/STEM.gp and draws DIR/STEM.png. Returns an empty string on
/// success, else why the PNG was not drawn (the script is written anyway).
/// Throws std::runtime_error when the script cannot be written.
std::string draw_figure(const Figure& figure, const std::filesystem::path& dir,
                        const std::string& stem);

/// At most `max_points` of (x, y) for a line plot: every sample when there
/// are few, else the minimum and the maximum of each of max_points/2 equal
/// runs of samples, in time order, so spikes and plateaus both survive.
void decimate_envelope(const std::vector<double>& x, const std::vector<double>& y,
                       std::size_t max_points, std::vector<double>& x_out,
                       std::vector<double>& y_out);

}  // namespace gran
