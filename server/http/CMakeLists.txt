# gran_http: the REST API and the static frontend over cpp-httplib; granserve.
add_library(gran_http STATIC
  http_server.cpp
  api_errors.cpp
  analysis_routes.cpp
  analysis_tasks.cpp
  movie_routes.cpp
  phase_routes.cpp
  meta_routes.cpp
  session_routes.cpp
  http_query.cpp
  request_screen.cpp
  connection_guard.cpp
  server_options.cpp
)
# The OpenAPI document, embedded so that /api/openapi.json needs no files.
file(READ "${PROJECT_SOURCE_DIR}/docs/openapi.json" GRAN_OPENAPI_JSON)
configure_file(openapi_text.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/openapi_text.cpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/docs/openapi.json")
target_sources(gran_http PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/openapi_text.cpp")
target_compile_definitions(gran_http PRIVATE GRAN_VERSION="${PROJECT_VERSION}")
target_link_libraries(gran_http PUBLIC gran_sessions gran_render gran_io PkgConfig::HTTPLIB
  Threads::Threads PRIVATE gran_warnings)
gran_layer(gran_http server/http ALLOW core/util core/edmd core/meanfield core/analysis
  server/io server/render server/sessions FORBID ${GRAN_LIBAV_FORBID})

add_executable(granserve granserve_main.cpp)
target_link_libraries(granserve PRIVATE gran_http gran_warnings)
# build/server/granserve, as the README and scripts/start say.
set_target_properties(granserve PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/server")
