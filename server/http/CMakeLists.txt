# gran_http: the REST API and the static frontend over cpp-httplib; granserve.
add_library(gran_http STATIC
  http_server.cpp
  api_errors.cpp
  analysis_routes.cpp
  movie_routes.cpp
  frame_routes.cpp
  phase_routes.cpp
  sweep_routes.cpp
  meta_routes.cpp
  session_routes.cpp
  http_query.cpp
  request_screen.cpp
  access_policy.cpp
  connection_guard.cpp
  server_options.cpp
)
# The OpenAPI document, embedded so that /api/openapi.json needs no files: as
# raw-string pieces of about 16 KiB, cut after a line end, that the program
# joins (one literal beyond 65536 characters is more than C++ promises, and
# clang's -Wpedantic says so; the document is past that).
file(READ "${PROJECT_SOURCE_DIR}/docs/openapi.json" GRAN_OPENAPI_REST)
set(GRAN_OPENAPI_PIECES "")
while(NOT GRAN_OPENAPI_REST STREQUAL "")
  string(LENGTH "${GRAN_OPENAPI_REST}" length)
  set(cut ${length})
  if(length GREATER 16384)
    string(SUBSTRING "${GRAN_OPENAPI_REST}" 16384 -1 tail)
    string(FIND "${tail}" "\n" newline)
    if(newline GREATER_EQUAL 0)
      math(EXPR cut "16384 + ${newline} + 1")
    endif()
  endif()
  string(SUBSTRING "${GRAN_OPENAPI_REST}" 0 ${cut} piece)
  string(SUBSTRING "${GRAN_OPENAPI_REST}" ${cut} -1 GRAN_OPENAPI_REST)
  string(APPEND GRAN_OPENAPI_PIECES "      R\"gran_openapi(${piece})gran_openapi\",\n")
endwhile()
configure_file(openapi_text.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/openapi_text.cpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/docs/openapi.json")
target_sources(gran_http PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/openapi_text.cpp")
target_compile_definitions(gran_http PRIVATE GRAN_VERSION="${PROJECT_VERSION}")
target_link_libraries(gran_http PUBLIC gran_sessions gran_render gran_io PkgConfig::HTTPLIB
  Threads::Threads PRIVATE gran_warnings)
gran_layer(gran_http server/http ALLOW core/util core/edmd core/meanfield core/analysis
  server/io server/render server/sessions server/sweep FORBID ${GRAN_LIBAV_FORBID})

add_executable(granserve granserve_main.cpp)
target_link_libraries(granserve PRIVATE gran_http gran_warnings)
# build/server/granserve, as the README and scripts/start say.
set_target_properties(granserve PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/server")
