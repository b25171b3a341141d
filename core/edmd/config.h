// Configuration of an event-driven run: a plain struct with defaults at the
// member and a validate() that lists every problem by field name. Units are
// physical and CGS throughout: cm, g, s, Hz; energies in erg.
//
// The JSON codec lives in server/config_json.*; core never sees JSON.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gran {

/// One value of an enum and its name in presets, state files and messages.
/// Each enum below has one table of them, which to_string and from_string
/// read (and the JSON codec's choices), so a value's name is written once.
template <class E>
struct Named {
  E value;
  const char* name;
};

/// The name of `value` in `table` ("?" when absent).
template <class E, std::size_t N>
constexpr const char* name_in(const Named<E> (&table)[N], E value) {
  for (const Named<E>& n : table)
    if (n.value == value) return n.name;
  return "?";
}

/// The value named `name` in `table`; false when none is.
template <class E, std::size_t N>
bool value_in(const Named<E> (&table)[N], const std::string& name, E& value) {
  for (const Named<E>& n : table) {
    if (name == n.name) {
      value = n.value;
      return true;
    }
  }
  return false;
}

/// One problem with a configuration: the dotted key path, the value as the
/// user gave it, and what is allowed.
struct ConfigIssue {
  std::string field;    ///< dotted path, e.g. "species.1.mass"
  std::string value;    ///< the offending value, printed
  std::string allowed;  ///< what is allowed, e.g. "> 0"
};

/// Formats an issue as "field = value: allowed".
std::string to_string(const ConfigIssue& issue);

/// Every issue, "field = value: allowed; field = ...", in order.
std::string join_issues(const std::vector<ConfigIssue>& issues);

/// Thrown when a configuration (of the engine, the mean-field model or a
/// phase sweep) cannot be run; issues() names every problem and its field.
/// An invalid_argument, so that callers may catch it with the other
/// refusals of bad input.
class ConfigError : public std::invalid_argument {
 public:
  /// what(): "invalid SUBJECT: " then join_issues(issues).
  explicit ConfigError(std::vector<ConfigIssue> issues, const std::string& subject = "configuration");
  const std::vector<ConfigIssue>& issues() const { return issues_; }

 private:
  std::vector<ConfigIssue> issues_;
};

struct SpeciesDef {
  std::string name = "light";
  int count = 60;
  double mass = 6.545e-2;  ///< g
  double diameter = 0.5;   ///< cm
};

struct BoxDef {
  double width = 17.0;    ///< Lx, cm (34 sigma, the snapshot box): the whole box, all compartments
  double height = 41.2;   ///< Lz, cm
  bool periodic_x = false;
  bool periodic_z = false;
};

struct BarrierDef {
  double height = 6.0;     ///< h, cm, measured from the base's mean height z = 0
  double thickness = 0.0;  ///< cm; 0 is the paper's zero-thickness wall
};

enum class RestitutionLaw { kVelocityDependent, kConstant };
inline constexpr Named<RestitutionLaw> kRestitutionLawNames[] = {
    {RestitutionLaw::kVelocityDependent, "velocity_dependent"}, {RestitutionLaw::kConstant, "constant"}};
const char* to_string(RestitutionLaw law);
bool from_string(const std::string& name, RestitutionLaw& law);

/// The restitution of a grain-base collision, in the base's frame.
enum class BaseLaw {
  kElastic,            ///< e = 1
  kConstant,           ///< e = restitution.base
  kVelocityDependent,  ///< e = alpha(Vn) with the disks' r and v0, Vn = vz - v_base
};
inline constexpr Named<BaseLaw> kBaseLawNames[] = {{BaseLaw::kElastic, "elastic"},
                                                   {BaseLaw::kConstant, "constant"},
                                                   {BaseLaw::kVelocityDependent, "velocity_dependent"}};
const char* to_string(BaseLaw law);
bool from_string(const std::string& name, BaseLaw& law);

struct RestitutionDef {
  RestitutionLaw law = RestitutionLaw::kVelocityDependent;
  double r = 0.85;     ///< restitution above v0 (or the constant value)
  double v0 = 0.0;     ///< cm/s; 0 means the paper's sqrt(g sigma)
  /// The base's law. The default is the fidelity study's winner, the paper's
  /// alpha(Vn) "for all types of collision" (docs/reproduction.md); kElastic,
  /// the other reading of the text, is the printed reading's.
  BaseLaw base_law = BaseLaw::kVelocityDependent;
  double base = 1.0;   ///< restitution of the base in its own frame (kConstant only)
};

enum class Waveform { kTriangle, kSawtooth, kSine, kNone };
inline constexpr Named<Waveform> kWaveformNames[] = {{Waveform::kTriangle, "triangle"},
                                                    {Waveform::kSawtooth, "sawtooth"},
                                                    {Waveform::kSine, "sine"},
                                                    {Waveform::kNone, "none"}};
const char* to_string(Waveform waveform);
bool from_string(const std::string& name, Waveform& waveform);

struct DriveDef {
  /// The fidelity study's winner (docs/reproduction.md): the sawtooth, rising
  /// through the stroke and dropping back, a departure from the text's
  /// symmetric sawtooth (the triangle), which is kTriangle.
  Waveform waveform = Waveform::kSawtooth;
  double amplitude = 0.2;   ///< A, cm, as printed: R (eq. R) is computed from it
  double frequency = 47.0;  ///< nu, Hz
  /// Calibration factor: the base moves with half stroke scale * amplitude.
  /// 1 is the printed reading (0.5 the whole-stroke one); the default is the
  /// fidelity study's value, fitted to figpdv's four v_x^rms
  /// (docs/reproduction.md).
  double scale = 0.7482;
  /// The half stroke the base really moves with, cm.
  double effective_amplitude() const { return scale * amplitude; }
};

enum class InitialLayout { kRandom, kLattice };
inline constexpr Named<InitialLayout> kInitialLayoutNames[] = {{InitialLayout::kRandom, "random"},
                                                              {InitialLayout::kLattice, "lattice"}};
const char* to_string(InitialLayout layout);
bool from_string(const std::string& name, InitialLayout& layout);

struct InitialDef {
  double temperature = 100.0;  ///< erg: <m v^2/2> per particle, Maxwellian
  InitialLayout layout = InitialLayout::kRandom;
};

/// The neighbour grid (core/edmd/cell_grid.h): how large its cells are.
struct GridDef {
  /// Cell side, cm. 0 (the default): adaptive, the engine picks it from the
  /// density the disks see (simulation_impl.h, kCellTargetMates); > 0: this
  /// side, fixed (at least the largest diameter, at most the box).
  double cell_side = 0.0;
};

/// At most this many species (SimConfig::validate).
inline constexpr std::size_t kMaxSpecies = 16;

/// Everything an event-driven run needs. Defaults are the paper's Section V
/// parameters with the `snapshot` width.
struct SimConfig {
  std::vector<SpeciesDef> species = {
      {"light", 60, 6.545e-2, 0.5},
      {"heavy", 30, 5.236e-1, 0.5},
  };
  BoxDef box;
  int compartments = 2;  ///< 1 means no barrier; K-1 evenly spaced barriers
  BarrierDef barrier;
  double gravity = 981.0;  ///< cm/s^2 along -z
  RestitutionDef restitution;
  DriveDef drive;
  InitialDef initial;
  std::uint64_t seed = 1;
  GridDef grid;

  /// Every problem with this configuration; empty when it can be run.
  std::vector<ConfigIssue> validate() const;

  int total_count() const;
  /// Number-weighted mean diameter: the sigma of eq. (R) and of v0.
  double mean_diameter() const;
  /// The cutoff velocity v0 of alpha(Vn): restitution.v0, or sqrt(g sigma).
  double cutoff_velocity() const;
  /// The largest cell side of the neighbour grid: the box, a third of a
  /// periodic side (a periodic direction needs 3 cells), cm.
  double max_cell_side() const;
};

}  // namespace gran
