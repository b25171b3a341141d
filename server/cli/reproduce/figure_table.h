// The figures of gransim reproduce, in one table (ninja's kTools[]): each
// row names a figure, says whether --all runs it, how long its event-driven
// runs are, which panel presets are its own, and holds the functions that
// plan its runs, run what is not a plain run, draw it and write its section
// of the report. run_reproduction (reproduce.cpp), the report
// (reproduce_report.cpp) and `gransim reproduce --help` iterate it; a new
// figure is a new row and its functions, nothing else.
#pragma once

#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "server/cli/reproduce/reproduce.h"
#include "server/cli/reproduce/reproduce_report.h"
#include "server/cli/reproduce/reproduce_runs.h"
#include "server/io/presets.h"

namespace gran {

struct FigureEntry;

/// What a figure adds to a reproduction: event-driven runs, mean-field runs
/// and phase diagrams, all run together on the job pool.
struct FigurePlan {
  const ReproduceOptions& options;
  std::vector<EdSpec>& ed;
  std::vector<MfSpec>& mf;
  std::vector<std::string>& phases;

  /// The run length of `figure`'s event-driven runs (--cycles, or its row's).
  double cycles(const FigureEntry& figure) const;
  /// An event-driven run once per seed of --seeds (the first keeps the stem).
  void add_ed(const EdSpec& spec);
  /// One panel (e.g. panels4-C, mft_solut-B) of `figure`.
  void add_panel(const FigureEntry& figure, const std::string& preset);
};

/// What a figure's extra work (the fidelity study, ed-phase1, regime-axis) gets.
struct FigureContext {
  const ReproduceOptions& options;
  const PresetStore& store;
  int jobs;
  ReproductionResults& results;
};

enum class FigureStage : unsigned char {
  kPooled,  ///< its runs go on the shared pool (plan)
  kFirst,   ///< run alone before the pool, using every job (the fidelity study)
  kAfter,   ///< run after the pool, reading its results (regime-axis, ed-phase1)
};

/// One row of the table (written with designated initializers: a field left
/// out is off, zero or none).
struct FigureEntry {
  const char* name = nullptr;     ///< --figure NAME
  bool in_all = false;            ///< run by --all (the others are long)
  bool under_mpi = false;         ///< its runs are sweeps over the ranks: allowed under mpirun
  bool mean_field = false;        ///< its panels are mean-field runs
  FigureStage stage = FigureStage::kPooled;  ///< beside the bools: no padding
  double cycles = 0.0;            ///< default run length of its event-driven runs
  const char* panels = nullptr;   ///< its panels are PANELS-A..D
  const char* caption = "";       ///< the paper's parameters, for headings and plot titles
  void (*plan)(const FigureEntry&, FigurePlan&) = nullptr;    ///< queues pooled runs
  void (*run)(const FigureEntry&, FigureContext&) = nullptr;  ///< kFirst / kAfter work
  void (*draw)(const FigureEntry&, ReproductionResults&, const ReproduceOptions&) = nullptr;
  void (*report)(const FigureEntry&, std::ostringstream&, const ReproductionResults&) = nullptr;
};

/// Every figure, in report order (those of --all first).
std::span<const FigureEntry> figure_table();
/// The row of `name`, or nullptr.
const FigureEntry* find_figure(std::string_view name);
/// The figure a panel preset belongs to ("panels4-freq-C" -> panels4-freq),
/// or nullptr.
const FigureEntry* figure_of_panel(std::string_view preset);

}  // namespace gran
