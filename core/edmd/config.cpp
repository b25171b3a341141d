#include "core/edmd/config.h"

#include <algorithm>
#include <cmath>

#include "core/util/format.h"

namespace gran {

std::string to_string(const ConfigIssue& issue) {
  return issue.field + " = " + issue.value + ": " + issue.allowed;
}

std::string join_issues(const std::vector<ConfigIssue>& issues) {
  std::string s;
  for (const ConfigIssue& issue : issues) s += (s.empty() ? "" : "; ") + to_string(issue);
  return s;
}

ConfigError::ConfigError(std::vector<ConfigIssue> issues, const std::string& subject)
    : std::invalid_argument("invalid " + subject + ": " + join_issues(issues)),
      issues_(std::move(issues)) {}

const char* to_string(RestitutionLaw law) { return name_in(kRestitutionLawNames, law); }
const char* to_string(BaseLaw law) { return name_in(kBaseLawNames, law); }
const char* to_string(Waveform waveform) { return name_in(kWaveformNames, waveform); }
const char* to_string(InitialLayout layout) { return name_in(kInitialLayoutNames, layout); }
bool from_string(const std::string& name, RestitutionLaw& law) {
  return value_in(kRestitutionLawNames, name, law);
}
bool from_string(const std::string& name, BaseLaw& law) { return value_in(kBaseLawNames, name, law); }
bool from_string(const std::string& name, Waveform& waveform) {
  return value_in(kWaveformNames, name, waveform);
}
bool from_string(const std::string& name, InitialLayout& layout) {
  return value_in(kInitialLayoutNames, name, layout);
}

namespace {

// Collects issues with a uniform wording; each check names the field.
class Checker {
 public:
  explicit Checker(std::vector<ConfigIssue>& issues) : issues_(issues) {}

  void positive(const std::string& field, double value) {
    if (!(std::isfinite(value) && value > 0.0)) add(field, shortest(value), "a finite number > 0");
  }
  void non_negative(const std::string& field, double value) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      add(field, shortest(value), "a finite number >= 0");
    }
  }
  /// A finite number in [lo, hi]; `unit` ends the message.
  void within(const std::string& field, double value, double lo, double hi, const char* unit) {
    if (!(std::isfinite(value) && value >= lo && value <= hi)) {
      add(field, shortest(value),
          "a number in [" + shortest(lo) + ", " + shortest(hi) + "]" + (*unit ? " " : "") + unit);
    }
  }
  void in_unit_interval(const std::string& field, double value) {
    if (!(value > 0.0 && value <= 1.0)) add(field, shortest(value), "a number in (0, 1]");
  }
  void add(const std::string& field, const std::string& value, const std::string& allowed) {
    issues_.push_back({field, value, allowed});
  }

 private:
  std::vector<ConfigIssue>& issues_;
};

}  // namespace

int SimConfig::total_count() const {
  int n = 0;
  for (const SpeciesDef& s : species) n += s.count;
  return n;
}

double SimConfig::mean_diameter() const {
  double sum = 0.0;
  int n = 0;
  for (const SpeciesDef& s : species) {
    sum += s.count * s.diameter;
    n += s.count;
  }
  return n > 0 ? sum / n : 0.0;
}

double SimConfig::cutoff_velocity() const {
  if (restitution.v0 > 0.0) return restitution.v0;
  return std::sqrt(gravity * mean_diameter());
}

double SimConfig::max_cell_side() const {
  return std::min(box.periodic_x ? box.width / 3.0 : box.width,
                  box.periodic_z ? box.height / 3.0 : box.height);
}

std::vector<ConfigIssue> SimConfig::validate() const {
  std::vector<ConfigIssue> issues;
  Checker check(issues);

  if (species.empty() || species.size() > kMaxSpecies) {
    check.add("species", std::to_string(species.size()) + " entries",
              "1 to " + std::to_string(kMaxSpecies) + " species");
  }
  double max_diameter = 0.0;
  double disk_area = 0.0;
  for (std::size_t i = 0; i < species.size(); ++i) {
    const SpeciesDef& s = species[i];
    const std::string key = "species." + std::to_string(i);
    if (s.count < 0) check.add(key + ".count", std::to_string(s.count), "an integer >= 0");
    check.positive(key + ".mass", s.mass);
    check.positive(key + ".diameter", s.diameter);
    if (s.mass > 0.0) check.within(key + ".mass", s.mass, 1e-12, 1e12, "g");
    if (s.diameter > 0.0) check.within(key + ".diameter", s.diameter, 1e-6, 1e4, "cm");
    if (s.diameter > max_diameter) max_diameter = s.diameter;
    if (s.count > 0 && s.diameter > 0.0) disk_area += s.count * M_PI * s.diameter * s.diameter / 4;
  }
  if (total_count() <= 0) check.add("species", "0 disks in total", "at least one disk");

  check.positive("box.width", box.width);
  check.positive("box.height", box.height);
  if (box.width > 0.0) check.within("box.width", box.width, 1e-6, 1e6, "cm");
  if (box.height > 0.0) check.within("box.height", box.height, 1e-6, 1e6, "cm");
  if (std::isfinite(box.width) && box.width > 0 && std::isfinite(box.height) && box.height > 0) {
    if (max_diameter >= box.width) {
      check.add("box.width", shortest(box.width),
                "> the largest diameter " + shortest(max_diameter));
    }
    // Checked only with a drive in range, so that the field named first is
    // the drive's when the drive is what is wrong.
    const bool drive_in_range = drive.amplitude >= 0.0 && drive.amplitude <= box.height &&
                                drive.scale > 0.0 && drive.scale <= 10.0;
    const double stroke = 2 * drive.effective_amplitude();
    if (drive_in_range && max_diameter + stroke >= box.height) {
      check.add("box.height", shortest(box.height),
                "> the largest diameter plus the stroke 2 scale A = " +
                    shortest(max_diameter + stroke));
    }
    // Random placement of hard disks jams near an area fraction of 0.55.
    const double area_fraction = disk_area / (box.width * box.height);
    if (area_fraction > 0.5) {
      check.add("species", "area fraction " + shortest(area_fraction),
                "disks covering at most 0.5 of the box (so an initial state can be placed)");
    }
  }

  if (compartments < 1 || compartments > 64) {
    check.add("compartments", std::to_string(compartments), "an integer from 1 to 64");
  }
  if (compartments > 1) {
    check.positive("barrier.height", barrier.height);
    if (barrier.height >= box.height) {
      check.add("barrier.height", shortest(barrier.height),
                "< box.height = " + shortest(box.height));
    }
    check.non_negative("barrier.thickness", barrier.thickness);
    if (compartments > 0 && barrier.thickness >= box.width / compartments) {
      check.add("barrier.thickness", shortest(barrier.thickness),
                "< the compartment width " + shortest(box.width / compartments));
    }
    if (box.periodic_x) {
      check.add("box.periodic_x", "true", "false when compartments > 1 (barriers need walls)");
    }
  }

  check.non_negative("gravity", gravity);
  if (gravity >= 0.0) check.within("gravity", gravity, 0.0, 1e7, "cm/s^2");
  if (box.periodic_z && gravity != 0.0) {
    check.add("box.periodic_z", "true", "false when gravity != 0");
  }
  if (box.periodic_z && drive.waveform != Waveform::kNone) {
    check.add("box.periodic_z", "true", "false unless drive.waveform is \"none\"");
  }

  check.in_unit_interval("restitution.r", restitution.r);
  check.non_negative("restitution.v0", restitution.v0);
  if (restitution.v0 >= 0.0) check.within("restitution.v0", restitution.v0, 0.0, 1e8, "cm/s");
  if (restitution.law == RestitutionLaw::kVelocityDependent && restitution.v0 == 0.0 &&
      gravity == 0.0) {
    check.add("restitution.v0", "0 (sqrt(g sigma) with g = 0)",
              "> 0 when gravity is 0 and the law is velocity_dependent");
  }
  check.in_unit_interval("restitution.base", restitution.base);
  if (restitution.base_law != BaseLaw::kConstant && restitution.base != 1.0) {
    check.add("restitution.base", shortest(restitution.base),
              std::string("1 unless restitution.base_law is \"constant\" (it is \"") +
                  to_string(restitution.base_law) + "\")");
  }

  if (drive.waveform != Waveform::kNone) {
    check.non_negative("drive.amplitude", drive.amplitude);
    check.positive("drive.frequency", drive.frequency);
    // A cycle must end in reasonable simulated time (1e-300 Hz never did),
    // and a period must be longer than round-off of the clock.
    if (drive.frequency > 0.0) check.within("drive.frequency", drive.frequency, 1e-2, 1e6, "Hz");
    if (drive.amplitude >= 0.0 && std::isfinite(box.height)) {
      check.within("drive.amplitude", drive.amplitude, 0.0, box.height, "cm (at most box.height)");
    }
  } else {
    check.non_negative("drive.frequency", drive.frequency);
  }

  if (!(drive.scale > 0.0 && drive.scale <= 10.0)) {
    check.add("drive.scale", shortest(drive.scale), "a number in (0, 10]");
  }

  check.non_negative("initial.temperature", initial.temperature);
  if (initial.temperature >= 0.0) {
    check.within("initial.temperature", initial.temperature, 0.0, 1e15, "erg");
  }

  if (grid.cell_side != 0.0) {
    double d_max = 0.0;
    for (const SpeciesDef& s : species) d_max = std::max(d_max, s.diameter);
    const double side_max = max_cell_side();
    if (!(std::isfinite(grid.cell_side) && grid.cell_side >= d_max &&
          grid.cell_side <= side_max)) {
      check.add("grid.cell_side", shortest(grid.cell_side),
                "0 (adaptive) or a side in cm from the largest diameter (" + shortest(d_max) +
                    ") to " + shortest(side_max) + " (the box" +
                    (box.periodic_x || box.periodic_z ? ", a third of a periodic side" : "") +
                    ")");
    }
  }
  return issues;
}

}  // namespace gran
