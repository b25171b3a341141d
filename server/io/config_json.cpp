#include "server/io/config_json.h"

#include <string>

#include "core/analysis/control_parameter.h"
#include "core/edmd/drive.h"
#include "core/util/format.h"
#include "server/io/json_reader.h"
#include "server/io/mean_field_json.h"
#include "server/io/presets.h"

namespace gran {

namespace {

using nlohmann::json;

SpeciesDef read_species(const json& j, const std::string& path) {
  SpeciesDef s;
  ObjectReader in(j, path);
  in.string("name", s.name);
  in.integer("count", s.count, 0, 10'000'000);
  in.number("mass", s.mass);
  in.number("diameter", s.diameter);
  in.finish();
  return s;
}

}  // namespace

void throw_if_invalid(const SimConfig& config) {
  const std::vector<ConfigIssue> issues = config.validate();
  if (issues.empty()) return;
  throw FieldError(issues.front().field, join_issues(issues));
}

SimConfig sim_config_from_json(const json& doc) {
  SimConfig c;
  ObjectReader in(doc, "");
  in.ignore(preset_metadata_keys());
  if (const json* model = in.get("model"); model && *model != "edmd") {
    throw FieldError("model", "got " + show_json(*model) + ": this reader takes \"edmd\"");
  }
  if (const json* list = in.get("species")) {
    if (!list->is_array() || list->empty()) {
      throw FieldError("species", "expected a non-empty list of {name, count, mass, diameter}");
    }
    c.species.clear();
    for (std::size_t i = 0; i < list->size(); ++i) {
      c.species.push_back(read_species((*list)[i], "species." + std::to_string(i)));
    }
  }
  if (const json* box = in.get("box")) {
    ObjectReader b(*box, "box");
    b.number("width", c.box.width);
    b.number("height", c.box.height);
    b.boolean("periodic_x", c.box.periodic_x);
    b.boolean("periodic_z", c.box.periodic_z);
    b.finish();
  }
  in.integer("compartments", c.compartments, 1, 64);
  if (const json* barrier = in.get("barrier")) {
    ObjectReader b(*barrier, "barrier");
    b.number("height", c.barrier.height);
    b.number("thickness", c.barrier.thickness);
    b.finish();
  }
  in.number("gravity", c.gravity);
  if (const json* rest = in.get("restitution")) {
    ObjectReader r(*rest, "restitution");
    r.choice("law", kRestitutionLawNames, c.restitution.law);
    r.number("r", c.restitution.r);
    r.number("v0", c.restitution.v0);
    r.choice("base_law", kBaseLawNames, c.restitution.base_law);
    r.number("base", c.restitution.base);
    r.finish();
  }
  if (const json* drive = in.get("drive")) {
    ObjectReader d(*drive, "drive");
    d.choice("waveform", kWaveformNames, c.drive.waveform);
    d.number("amplitude", c.drive.amplitude);
    d.number("frequency", c.drive.frequency);
    d.number("scale", c.drive.scale);
    d.finish();
  }
  if (const json* init = in.get("initial")) {
    ObjectReader i(*init, "initial");
    i.number("temperature", c.initial.temperature);
    i.choice("layout", kInitialLayoutNames, c.initial.layout);
    i.finish();
  }
  in.unsigned_integer("seed", c.seed);
  if (const json* grid = in.get("grid")) {
    ObjectReader g(*grid, "grid");
    g.number("cell_side", c.grid.cell_side);
    g.finish();
  }
  in.finish();
  throw_if_invalid(c);
  return c;
}

json to_json(const SimConfig& c) {
  json species = json::array();
  for (const SpeciesDef& s : c.species) {
    species.push_back({{"name", s.name}, {"count", s.count}, {"mass", s.mass},
                       {"diameter", s.diameter}});
  }
  return {
      {"model", "edmd"},
      {"species", species},
      {"box",
       {{"width", c.box.width},
        {"height", c.box.height},
        {"periodic_x", c.box.periodic_x},
        {"periodic_z", c.box.periodic_z}}},
      {"compartments", c.compartments},
      {"barrier", {{"height", c.barrier.height}, {"thickness", c.barrier.thickness}}},
      {"gravity", c.gravity},
      {"restitution",
       {{"law", to_string(c.restitution.law)},
        {"r", c.restitution.r},
        {"v0", c.restitution.v0},
        {"base_law", to_string(c.restitution.base_law)},
        {"base", c.restitution.base}}},
      {"drive",
       {{"waveform", to_string(c.drive.waveform)},
        {"amplitude", c.drive.amplitude},
        {"frequency", c.drive.frequency},
        {"scale", c.drive.scale}}},
      {"initial",
       {{"temperature", c.initial.temperature}, {"layout", to_string(c.initial.layout)}}},
      {"seed", c.seed},
      {"grid", {{"cell_side", c.grid.cell_side}}},
  };
}

json drive_json(const SimConfig& c) {
  const BaseMotion base = BaseMotion::from(c.drive);
  return {{"waveform", to_string(c.drive.waveform)},
          {"frequency", c.drive.frequency},
          {"amplitude_printed", c.drive.amplitude},
          {"scale", c.drive.scale},
          {"amplitude_effective", c.drive.effective_amplitude()},
          {"amplitude_triangle_equivalent", triangle_equivalent_amplitude(c.drive)},
          {"base_speed_max", base.max_speed()},
          {"base_law", to_string(c.restitution.base_law)},
          {"R_caption", json_number(control_parameter_R(c))},
          {"R_effective", json_number(effective_control_parameter_R(c))}};
}

std::vector<std::string> drive_departures(const SimConfig& c, const json& preset) {
  std::vector<std::string> out;
  if (c.drive.waveform == Waveform::kSawtooth) {
    out.push_back("the base follows an asymmetric sawtooth (rises, drops back at once); the "
                  "text says a symmetric sawtooth, the triangle");
  } else if (c.drive.waveform != Waveform::kTriangle) {
    out.push_back(std::string("the base follows a ") + to_string(c.drive.waveform) +
                  " wave; the text says a symmetric sawtooth, the triangle");
  }
  if (c.drive.scale != 1.0 && c.drive.scale != 0.5) {
    out.push_back("the drive amplitude is scaled by " + shortest(c.drive.scale) +
                  ", a fitted number (the text's A is half the stroke, scale 1, or the whole "
                  "stroke, 0.5)");
  }
  const json* caption = preset.is_object() && preset.contains("caption") ? &preset["caption"] : nullptr;
  if (caption && caption->is_object() && caption->contains("amplitude_printed") &&
      (*caption)["amplitude_printed"].is_number()) {
    const double printed = (*caption)["amplitude_printed"].get<double>();
    const double sigma = c.mean_diameter();
    if (printed != c.drive.amplitude) {
      out.push_back("A = " + significant(c.drive.amplitude / sigma, 3) + " sigma, not the caption's " +
                    significant(printed / sigma, 3) + " sigma: our conjecture, not the authors'");
    }
  }
  return out;
}

namespace {

template <class E, std::size_t N>
nlohmann::json names_of(const Named<E> (&table)[N]) {
  nlohmann::json out = nlohmann::json::array();
  for (const Named<E>& n : table) out.push_back(n.name);
  return out;
}

}  // namespace

nlohmann::json config_schema_json() {
  nlohmann::json edmd_defaults = to_json(SimConfig{});
  return {{"edmd",
           {{"defaults", edmd_defaults},
            {"choices",
             {{"drive.waveform", names_of(kWaveformNames)},
              {"restitution.law", names_of(kRestitutionLawNames)},
              {"restitution.base_law", names_of(kBaseLawNames)},
              {"initial.layout", names_of(kInitialLayoutNames)}}}}},
          {"meanfield", {{"defaults", mean_field_params_to_json(MeanFieldParams{})}}},
          {"metadata_keys", preset_metadata_keys()}};
}

}  // namespace gran
