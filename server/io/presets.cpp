#include "server/io/presets.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "server/io/config_json.h"
#include "server/io/json_reader.h"
#include "server/io/mean_field_json.h"

#ifndef GRAN_SOURCE_DIR
#define GRAN_SOURCE_DIR "."
#endif

namespace gran {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path default_presets_dir() {
  if (const char* env = std::getenv("GRAN_PRESETS_DIR"); env && *env) return env;
  return fs::path(GRAN_SOURCE_DIR) / "assets" / "presets";
}

fs::path default_web_root() {
  if (const char* env = std::getenv("GRAN_WEB_ROOT"); env && *env) return env;
  return fs::path(GRAN_SOURCE_DIR) / "web";
}

fs::path default_docs_dir() {
  if (const char* env = std::getenv("GRAN_DOCS_DIR"); env && *env) return env;
  return fs::path(GRAN_SOURCE_DIR) / "docs";
}

json read_json_file(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw FieldError("", file.string() + ": cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  return parse_json_text(text.str(), file.string());
}

namespace {

// Mean-field documents: the mean-field codec checks keys and values (and the
// sweep of phase presets).
void validate_meanfield_keys(const json& doc) { validate_mean_field_document(doc); }

}  // namespace

const std::vector<std::string>& preset_metadata_keys() {
  static const std::vector<std::string> keys = {"model",   "figure",  "panel",     "description",
                                                "paper",   "caption", "reproduces"};
  return keys;
}

void validate_model_document(const json& doc) {
  if (!doc.is_object()) throw FieldError("", "expected a JSON object");
  const auto model = doc.find("model");
  if (model == doc.end()) throw FieldError("model", "missing: allowed \"edmd\", \"meanfield\"");
  if (*model == "edmd") {
    sim_config_from_json(doc);
  } else if (*model == "meanfield") {
    validate_meanfield_keys(doc);
  } else {
    throw FieldError("model", "got " + show_json(*model) + ": allowed \"edmd\", \"meanfield\"");
  }
}

PresetStore::PresetStore(fs::path dir) : dir_(std::move(dir)) {}

std::vector<std::string> PresetStore::names() const {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool PresetStore::contains(const std::string& name) const {
  const auto list = names();
  return std::find(list.begin(), list.end(), name) != list.end();
}

json PresetStore::load(const std::string& name) const {
  const bool safe = !name.empty() && name.size() < 64 &&
                    std::all_of(name.begin(), name.end(), [](char ch) {
                      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' ||
                             ch == '_';
                    });
  if (!safe || !contains(name)) {
    std::string known;
    for (const std::string& n : names()) known += (known.empty() ? "" : ", ") + n;
    throw FieldError("preset", "unknown preset \"" + name + "\": allowed " + known);
  }
  const fs::path file = dir_ / (name + ".json");
  json doc = read_json_file(file);
  try {
    validate_model_document(doc);
  } catch (const FieldError& e) {
    throw FieldError(e.field(), file.string() + ": " + e.what());
  }
  return doc;
}

std::vector<PresetSummary> PresetStore::summaries() const {
  std::vector<PresetSummary> out;
  for (const std::string& name : names()) {
    const json doc = load(name);
    out.push_back({name, doc.value("model", ""), doc.value("figure", ""),
                   doc.value("description", "")});
  }
  return out;
}

}  // namespace gran
