// The public face of the event-driven engine: what granserve and gransim use.
// Everything behind it (System, predictors, collision rules, the event queue,
// the cell grid, observers) lives in its own core/ files.
//
// CONTRACT (drafted with the foundation; the engine may extend it, and keeps
// these calls working):
//   - the constructor validates the config and throws ConfigError listing
//     every problem (field, value, allowed);
//   - advance() runs on the caller's thread until the target time or event
//     budget, returns, and can be called again; it throws StalledError when
//     the simulated time stops advancing (inelastic collapse), never hangs;
//   - samples are taken every `sample_every` driving periods (or sample_dt
//     seconds) and queued; take_samples() moves them out;
//   - set_drive()/set_restitution() change parameters between advance() calls;
//   - save()/load() round-trip the whole state bit-identically.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/edmd/config.h"
#include "core/edmd/observables.h"
#include "core/edmd/sample.h"
#include "core/edmd/snapshot.h"

namespace gran {

/// Thrown when the simulated time stops advancing (e.g. inelastic collapse).
class StalledError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How often the occupation time series is sampled.
struct SamplingDef {
  double every_cycles = 1.0;  ///< > 0: one sample each this many periods
  double dt = 0.0;            ///< > 0 overrides every_cycles: seconds
  /// The time averages (profiles, histograms, temperatures) per sample
  /// interval: their unit, the "look" (exact mode), or the looks at the
  /// whole system taken, evenly spaced (look mode); 0 turns them off.
  int averages_per_sample = 16;
  /// How the time averages are taken (core/edmd/observers.h): exact
  /// integrals along every free flight, or looks at regular phases.
  enum class Averages { kExact, kLooks };
  Averages averages = Averages::kExact;
};

/// Why advance() returned.
enum class StopReason { kTimeReached, kEventBudget };

class Simulation {
 public:
  explicit Simulation(const SimConfig& config, SamplingDef sampling = {});
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  const SimConfig& config() const;
  double time() const;             ///< simulated seconds
  double cycle() const;            ///< driving periods since t = 0
  std::uint64_t events() const;    ///< events processed

  /// Runs until time() >= t_end or `max_events` more events were processed.
  StopReason advance(double t_end, std::uint64_t max_events = UINT64_MAX);

  /// Moves the samples taken since the last call out of the engine.
  std::vector<OccupationSample> take_samples();

  /// Changes the drive (amplitude cm, frequency Hz) at the current time; the
  /// base keeps its position continuous. Throws ConfigError on bad values.
  void set_drive(double amplitude, double frequency);
  /// Changes r of the restitution law. Throws ConfigError outside (0, 1].
  void set_restitution(double r);

  Snapshot snapshot() const;
  /// Accumulated profiles, histograms, collision statistics and energies.
  Observables observables() const;
  /// Closes the observers' open window now and returns what it gathered
  /// (profiles, v_x histograms and collisions since the previous call, or
  /// t = 0), as raw sums; observables() goes on counting the whole run.
  WindowTally take_window();

  /// Sum of m v^2/2 + m g z over the disks now, erg.
  double total_energy() const;
  /// Total momentum (g cm/s) now, along x and z.
  void momentum(double& px, double& pz) const;
  /// FNV-1a hash of the bits of the whole dynamical state (every disk's
  /// stored trajectory, collision counters, clocks, event count). Equal
  /// hashes: bit-identical runs. The value changes whenever the algorithm or
  /// its round-off changes, so it is compared between runs, not to a constant.
  std::uint64_t state_hash() const;
  /// Bytes held by the engine's arrays (particles, grid, queue, observers).
  std::size_t memory_bytes() const;
  /// The side of the neighbour grid's cells now, cm: adapted during the run
  /// to the density the disks see (simulation_impl.h, kCellTargetMates).
  double cell_side() const;
  /// Every violated invariant (core/edmd/invariants.h), empty when all hold.
  std::vector<std::string> check_invariants() const;

  /// Writes the whole state (config, particles, clocks, RNG, observers).
  void save(std::ostream& out) const;
  /// Reads what save() wrote; continuing gives the same bits.
  static Simulation load(std::istream& in);

 private:
  struct Impl;
  explicit Simulation(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace gran
