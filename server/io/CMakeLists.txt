# gran_io: one JSON codec per core result (config, observables, mean-field and
# phase documents, analyses, time series CSV/NDJSON, presets), errors, atomic
# files. Used by the CLI, the sessions and the reproduction alike.
add_library(gran_io STATIC
  json_reader.cpp
  json_path.cpp
  config_json.cpp
  mean_field_json.cpp
  analysis_json.cpp
  analysis_table.cpp
  timeseries_io.cpp
  observables_json.cpp
  presets.cpp
  atomic_file.cpp
  data_dir_lock.cpp
  extxyz.cpp
  base64.cpp
)
target_compile_definitions(gran_io PRIVATE GRAN_SOURCE_DIR="${GRAN_SOURCE_DIR}")
target_link_libraries(gran_io PUBLIC granular_core nlohmann_json::nlohmann_json
  PRIVATE gran_warnings)
gran_layer(gran_io server/io ALLOW core/util core/edmd core/meanfield core/analysis
  FORBID ${GRAN_IO_FORBID})
