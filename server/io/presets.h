// Presets: one JSON file per figure panel of the paper in assets/presets/.
// Loading validates the file strictly (unknown keys are errors naming the
// file and the key).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace gran {

/// $GRAN_PRESETS_DIR if set, else the source tree's assets/presets.
std::filesystem::path default_presets_dir();
/// $GRAN_WEB_ROOT if set, else the source tree's web/.
std::filesystem::path default_web_root();
/// The documentation granserve serves under /docs/ (GRAN_DOCS_DIR, else the
/// source tree's docs/).
std::filesystem::path default_docs_dir();

/// Reads and parses a JSON file; throws FieldError("", "FILE: ...") with the
/// parser's position when it does not parse or cannot be read.
nlohmann::json read_json_file(const std::filesystem::path& file);

/// A preset's metadata keys, which describe it and are not parameters:
/// model, figure, panel, description, paper, caption and reproduces (what
/// the paper reports and whether the default drive shows it, per claim).
const std::vector<std::string>& preset_metadata_keys();

/// Checks a preset or config document for its model ("edmd" or
/// "meanfield"); throws FieldError naming the bad key.
void validate_model_document(const nlohmann::json& doc);

struct PresetSummary {
  std::string name;
  std::string model;
  std::string figure;
  std::string description;
};

class PresetStore {
 public:
  explicit PresetStore(std::filesystem::path dir);

  const std::filesystem::path& dir() const { return dir_; }
  /// Sorted names of the *.json files in dir().
  std::vector<std::string> names() const;
  bool contains(const std::string& name) const;
  /// The validated document; throws FieldError whose message starts with the
  /// file path. Names may only hold letters, digits, '-' and '_'.
  nlohmann::json load(const std::string& name) const;
  std::vector<PresetSummary> summaries() const;

 private:
  std::filesystem::path dir_;
};

}  // namespace gran
