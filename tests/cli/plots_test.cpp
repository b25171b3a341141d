// server/cli/reproduce/plots.h: the gnuplot scripts of gransim reproduce's figures.
#include "server/cli/reproduce/plots.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

namespace gran {
namespace {

// The envelope keeps every spike and every plateau level, in time order.
TEST(Plots, DecimatedEnvelopeKeepsExtremesInOrder) {
  std::vector<double> x, y;
  for (int i = 0; i < 100000; ++i) {
    x.push_back(i);
    y.push_back(i == 31337 ? 100.0 : i == 77777 ? -50.0 : std::sin(i * 1e-4));
  }
  std::vector<double> xo, yo;
  decimate_envelope(x, y, 2000, xo, yo);
  EXPECT_LE(xo.size(), 2000u);
  EXPECT_TRUE(std::is_sorted(xo.begin(), xo.end()));
  EXPECT_EQ(*std::max_element(yo.begin(), yo.end()), 100.0);
  EXPECT_EQ(*std::min_element(yo.begin(), yo.end()), -50.0);
  // Few points: all kept.
  decimate_envelope({1, 2, 3}, {4, 5, 6}, 2000, xo, yo);
  EXPECT_EQ(yo, (std::vector<double>{4, 5, 6}));
}

// One datablock per series, titles quoted, NaN as a gap, an empty panel
// drawn as a frame saying so.
TEST(Plots, ScriptHoldsItsDataAndQuotesTitles) {
  Figure f;
  f.rows = 1;
  f.cols = 2;
  PlotPanel a;
  a.title = "say \"hi\"";
  PlotSeries s;
  s.title = "N_1";
  s.x = {1, 2, 3};
  s.y = {4, std::nan(""), 6};
  a.series.push_back(s);
  f.panels = {a, PlotPanel{}};
  const std::string g = gnuplot_script(f, "out.png");
  EXPECT_NE(g.find("set output \"out.png\""), std::string::npos);
  EXPECT_NE(g.find("$D0_0 << EOD\n1 4\n\n3 6\nEOD"), std::string::npos) << g;
  EXPECT_NE(g.find("set title \"say \\\"hi\\\"\""), std::string::npos) << g;
  EXPECT_NE(g.find("'no data'"), std::string::npos);
  EXPECT_NE(g.find("set multiplot layout 1,2"), std::string::npos);
}

// Titles are enhanced text (N_1 is N with a subscript 1); a name such as a
// family or a preset is escaped so that its _ shows as written: one
// backslash before it once gnuplot has read the double-quoted string.
TEST(Plots, LiteralTextKeepsItsUnderscoresInEnhancedMode) {
  EXPECT_EQ(plot_literal("sawtooth/velocity_dependent"), "sawtooth/velocity\\_dependent");
  EXPECT_EQ(plot_literal("a^b {c} @d &e ~f"), "a\\^b \\{c\\} \\@d \\&e \\~f");
  EXPECT_EQ(plot_literal("panels4-C: R = 39"), "panels4-C: R = 39");
  Figure f;
  PlotPanel a;
  PlotSeries s;
  s.title = plot_literal("mft_solut") + " R_{MF}";
  s.x = {1};
  s.y = {1};
  a.series.push_back(s);
  f.panels = {a};
  const std::string g = gnuplot_script(f, "out.png");
  // In the script: "mft\\_solut R_{MF}" (quoted() doubles the backslash).
  EXPECT_NE(g.find("title \"mft\\\\_solut R_{MF}\""), std::string::npos) << g;
}

TEST(Plots, DrawsAPngWhenGnuplotIsThere) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                        ("gran_plots_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Figure f;
  PlotPanel p;
  PlotSeries s;
  s.x = {0, 1, 2};
  s.y = {0, 1, 4};
  p.series.push_back(s);
  f.panels.push_back(p);
  const std::string why = draw_figure(f, dir, "square");
  EXPECT_TRUE(std::filesystem::exists(dir / "square.gp"));
  if (!gnuplot_available()) GTEST_SKIP() << why;
  EXPECT_EQ(why, "");
  EXPECT_GT(std::filesystem::file_size(dir / "square.png"), 1000u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gran
