#include "server/io/observables_json.h"

#include <string>
#include <vector>

#include "server/io/json_reader.h"

namespace gran {

using nlohmann::json;

namespace {

json histograms_json(const std::vector<std::vector<Histogram>>& by_compartment) {
  json out = json::array();
  for (const auto& per_species : by_compartment) {
    json row = json::array();
    for (const Histogram& h : per_species) row.push_back(histogram_json(h));
    out.push_back(row);
  }
  return out;
}

json vx_blocks_json(const Observables& o) {
  json by_compartment = json::array();
  for (const auto& per_species : o.vx_blocks) {
    json row = json::array();
    for (const std::vector<Histogram>& blocks : per_species) {
      json list = json::array();
      for (const Histogram& h : blocks) list.push_back(histogram_json(h));
      row.push_back(list);
    }
    by_compartment.push_back(row);
  }
  return {{"looks_per_block", o.vx_block_looks}, {"histograms", by_compartment}};
}

}  // namespace

json histogram_json(const Histogram& h) {
  return {{"lo", h.lo}, {"hi", h.hi}, {"counts", h.counts}, {"underflow", h.underflow},
          {"overflow", h.overflow}};
}

json profiles_json(const Profiles& p) {
  return {{"z", p.z}, {"density", p.density}, {"temperature", p.temperature}};
}

json observables_json(const Observables& o, const SimConfig& config) {
  json by_compartment = json::array();
  for (const Profiles& p : o.profiles_by_compartment) by_compartment.push_back(profiles_json(p));
  json kinds = json::object();
  for (const auto& [name, count] : o.events_by_kind) kinds[name] = count;
  json species = json::array();
  for (const SpeciesDef& s : config.species) species.push_back(s.name);
  return {
      {"species", species},
      {"duration", o.duration},
      {"samples", o.samples},
      {"collisions", o.collisions},
      {"base_collisions", o.base_collisions},
      {"energy",
       {{"injected", o.energy_injected},
        {"dissipated", o.energy_dissipated},
        {"initial", o.energy_initial},
        {"now", o.energy_now}}},
      {"temperature", o.temperature},
      {"pressure", json_number(o.pressure)},
      {"wall_flux",
       {{"left", o.wall_flux.left},
        {"right", o.wall_flux.right},
        {"top", o.wall_flux.top},
        {"base", o.wall_flux.base}}},
      {"profiles", profiles_json(o.profiles)},
      {"profiles_by_compartment", by_compartment},
      {"vx", histograms_json(o.vx)},
      {"vz", histograms_json(o.vz)},
      {"vx_blocks", vx_blocks_json(o)},
      {"center_of_mass_x", histogram_json(o.center_of_mass_x)},
      {"events_by_kind", kinds},
      {"stale_events", o.stale_events},
  };
}

Histogram histogram_from_json(const json& j) {
  Histogram h;
  h.lo = j.at("lo").get<double>();
  h.hi = j.at("hi").get<double>();
  h.counts = j.at("counts").get<std::vector<double>>();
  h.underflow = j.value("underflow", 0.0);
  h.overflow = j.value("overflow", 0.0);
  return h;
}

std::vector<Histogram> vx_blocks_from_json(const json& observables, std::size_t compartment,
                                           std::size_t species, double& looks_per_block) {
  std::vector<Histogram> out;
  looks_per_block = 0.0;
  const auto it = observables.find("vx_blocks");
  if (it == observables.end() || !it->is_object()) return out;  // an older file: none
  looks_per_block = it->value("looks_per_block", 0.0);
  const json& h = it->at("histograms");
  if (compartment >= h.size() || species >= h.at(compartment).size()) return out;
  for (const json& one : h.at(compartment).at(species)) out.push_back(histogram_from_json(one));
  return out;
}

Profiles profiles_from_json(const json& j) {
  Profiles p;
  p.z = j.at("z").get<std::vector<double>>();
  p.density = j.at("density").get<std::vector<std::vector<double>>>();
  p.temperature = j.at("temperature").get<std::vector<std::vector<double>>>();
  return p;
}

}  // namespace gran
