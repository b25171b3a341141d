# granserve_lib: HTTP, JSON codecs, rendering; the executables are it plus main().
add_library(granserve_lib STATIC
  # foundation
  config_json.cpp
  http_server.cpp
  http_query.cpp
  request_screen.cpp
  connection_guard.cpp
  json_path.cpp
  json_reader.cpp
  presets.cpp
  server_options.cpp
  cli_model.cpp
  # event-driven engine
  cli_run.cpp
  # mean-field model
  mean_field_json.cpp
  cli_meanfield.cpp
  cli_phase.cpp
  phase_jobs.cpp
  # sessions, rendering
  api_errors.cpp
  base64.cpp
  mean_field_engine.cpp
  render_worker.cpp
  renderer.cpp
  sample_series.cpp
  session.cpp
  session_engine.cpp
  session_manager.cpp
  atomic_file.cpp
  # analysis
  analysis_api.cpp
  analysis_json.cpp
  cli_analyze.cpp
  timeseries_io.cpp
  # reproduction
  reproduce.cpp
  reproduce_runs.cpp
  reproduce_figures.cpp
  reproduce_report.cpp
  ed_phase.cpp
  drive_study.cpp
  plots.cpp
  cli_reproduce.cpp
)
# The OpenAPI document, embedded so that /api/openapi.json needs no files.
file(READ "${PROJECT_SOURCE_DIR}/docs/openapi.json" GRAN_OPENAPI_JSON)
configure_file(openapi_text.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/openapi_text.cpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/docs/openapi.json")
target_sources(granserve_lib PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/openapi_text.cpp")
target_compile_features(granserve_lib PUBLIC cxx_std_20)
target_compile_definitions(granserve_lib
  PRIVATE GRAN_VERSION="${PROJECT_VERSION}" GRAN_SOURCE_DIR="${GRAN_SOURCE_DIR}")
target_link_libraries(granserve_lib
  PUBLIC granular_core nlohmann_json::nlohmann_json PkgConfig::HTTPLIB
         PkgConfig::OSMESA PNG::PNG Threads::Threads gran_sanitize
  PRIVATE gran_warnings)

add_executable(granserve granserve_main.cpp)
target_link_libraries(granserve PRIVATE granserve_lib gran_warnings)

add_executable(gransim gransim_main.cpp)
target_link_libraries(gransim PRIVATE granserve_lib gran_warnings)
