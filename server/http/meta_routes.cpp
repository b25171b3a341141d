// /api/health, /api/openapi.json, /api/schema, /api/presets and /api/presets/{name}.
#include <string>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/analysis/control_parameter.h"
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/http_server.h"
#include "server/http/routes.h"
#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/presets.h"

namespace gran {

namespace {

using nlohmann::json;

json preset_entry(const std::string& name, const json& doc) {
  json params = doc;
  for (const std::string& meta : preset_metadata_keys()) params.erase(meta);
  json entry = {{"name", name},
                {"model", doc.value("model", "")},
                {"figure", doc.value("figure", "")},
                {"panel", doc.contains("panel") ? doc["panel"] : json()},
                {"description", doc.value("description", "")},
                {"paper", doc.value("paper", "")},
                {"caption", doc.contains("caption") ? doc["caption"] : json::object()},
                {"reproduces", doc.contains("reproduces") ? doc["reproduces"] : json::array()},
                {"parameters", params}};
  if (doc.value("model", "") == "edmd") {
    const SimConfig config = sim_config_from_json(doc);
    entry["parameters"] = to_json(config);
    entry["parameters"].erase("model");
    entry["derived"] = {{"R", control_parameter_R(config)},
                        {"R_effective", json_number(effective_control_parameter_R(config))},
                        {"drive", drive_json(config)},
                        {"departures", drive_departures(config, doc)}};
  } else if (doc.contains("R_MF")) {
    entry["derived"] = {{"R_MF", doc["R_MF"]}};
  } else {
    entry["derived"] = json::object();
  }
  return entry;
}

}  // namespace

void install_meta_routes(const AddRoute& route, const PresetStore& presets,
                         const std::function<std::vector<std::string>()>& problems) {
  route("GET", "/api/health", [problems](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    const std::vector<std::string> now = problems();
    json body = {{"status", now.empty() ? "ok" : "degraded"}, {"version", granserve_version()}};
    if (!now.empty()) body["problems"] = now;
    send_json(res, 200, body);
  });

  route("GET", "/api/openapi.json", [](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    res.status = 200;
    res.set_content(openapi_json_text(), "application/json");
  });

  route("GET", "/api/schema", [](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    send_json(res, 200, config_schema_json());
  });

  route("GET", "/api/presets", [&presets](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    json list = json::array();
    for (const std::string& name : presets.names()) {
      list.push_back(preset_entry(name, presets.load(name)));
    }
    send_json(res, 200, {{"presets", list}});
  });

  route("GET", "/api/presets/([^/]+)", [&presets](const httplib::Request& req,
                                              httplib::Response& res) {
    check_query(req, {});
    const std::string name = req.matches[1];
    if (!presets.contains(name)) {
      throw ApiError(404, "no preset \"" + name + "\"; GET /api/presets lists them", "name");
    }
    send_json(res, 200, preset_entry(name, presets.load(name)));
  });
}

}  // namespace gran
