// The flags that name a gransim subcommand's model document (--preset,
// --config, --set) and the loading of that document, shared by gransim run,
// meanfield and phase.
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/cli/cli.h"
#include "server/io/json_path.h"
#include "server/io/json_reader.h"
#include "server/io/presets.h"

namespace gran {

bool parse_command_args(const std::vector<std::string>& args, const char* usage, ModelArgs& model,
                        const FlagHandler& flag) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return false;
    }
    const ArgValue value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw UsageError{a + " needs a value\n" + usage};
      return args[++i];
    };
    if (a == "--preset") {
      model.preset = value();
    } else if (a == "--config") {
      model.config = value();
    } else if (a == "--set") {
      model.sets.push_back(value());
    } else if (!flag(a, value)) {
      throw UsageError{"unknown argument '" + a + "'\n" + usage};
    }
  }
  return true;
}

nlohmann::json load_model_document(const ModelArgs& model, const std::string& kind) {
  if (model.sources() != 1)
    throw UsageError{"give exactly one of --preset NAME or --config FILE.json"};
  nlohmann::json doc = model.preset ? PresetStore(default_presets_dir()).load(*model.preset)
                                    : read_json_file(*model.config);
  if (kind == "edmd") {
    if (doc.contains("model") && doc["model"] != "edmd")
      throw FieldError("model", "got " + show_json(doc["model"]) +
                                    ": gransim run needs an \"edmd\" config (use gransim "
                                    "meanfield for mean-field presets)");
  } else if (!doc.is_object() || doc.value("model", "") != "meanfield") {
    throw FieldError("model", (model.preset ? "preset " + *model.preset : *model.config) +
                                  ": not a mean-field document (model must be \"meanfield\")");
  }
  for (const std::string& s : model.sets) apply_assignment(doc, s);
  return doc;
}

}  // namespace gran
