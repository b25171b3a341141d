include(GoogleTest)

# gran_add_test(NAME SOURCE LIBS lib...): one test executable per test file,
# its tests registered with CTest one by one.
function(gran_add_test name source)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main gran_warnings)
  target_compile_definitions(${name} PRIVATE GRAN_SOURCE_DIR="${GRAN_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "GRAN_SOURCE_DIR=${GRAN_SOURCE_DIR}")
endfunction()

# Shared fixtures: the paper's presets for the core tests, read through
# server/io (no HTTP server); api_test_support.h for the HTTP tests.
add_library(gran_test_support STATIC support/paper_presets.cpp)
target_link_libraries(gran_test_support PUBLIC gran_io gran_edmd PRIVATE gran_warnings)

# tests/<folder> mirrors core/<folder> and server/<folder>.
# core/edmd
foreach(t event_queue cell_grid simulation state_io observers exact_averages windows kinetic_theory predict drive collide
          base_law config pair_scan)
  gran_add_test(${t}_test edmd/${t}_test.cpp LIBS gran_edmd)
endforeach()
gran_add_test(invariants_test edmd/invariants_test.cpp LIBS gran_edmd gran_test_support)
gran_add_test(golden_hash_test edmd/golden_hash_test.cpp LIBS gran_edmd gran_test_support)
# core/util
gran_add_test(format_test util/format_test.cpp LIBS gran_util)
# core/meanfield
foreach(t mean_field cvode_integrator mean_field_analysis phase_diagram)
  gran_add_test(${t}_test meanfield/${t}_test.cpp LIBS gran_meanfield)
endforeach()
# core/analysis
foreach(t control_parameter residence velocity_fit krouskop_talbot regime scorecard profiles
          profile_record calibration)
  gran_add_test(${t}_test analysis/${t}_test.cpp LIBS gran_analysis)
endforeach()
gran_add_test(spectrum_test analysis/spectrum_test.cpp LIBS gran_analysis PkgConfig::FFTW3)
gran_add_test(panels4_test analysis/panels4_test.cpp LIBS gran_analysis gran_test_support)
# server/io
foreach(t config_json json_path presets mean_field_json timeseries_io atomic_file)
  gran_add_test(${t}_test io/${t}_test.cpp LIBS gran_io)
endforeach()
# server/render
gran_add_test(renderer_test render/renderer_test.cpp LIBS gran_render)
# Movies are checked by decoding them with libav (tests/support/movie_decode.h);
# built without libav, the tests check the 501 path instead.
if(GRAN_HAVE_LIBAV)
  add_library(gran_test_movie STATIC support/movie_decode.cpp)
  target_link_libraries(gran_test_movie PUBLIC PkgConfig::LIBAV PRIVATE gran_warnings)
  target_include_directories(gran_test_movie PUBLIC "${GRAN_SOURCE_DIR}")
  target_compile_definitions(gran_test_movie PUBLIC GRAN_HAVE_LIBAV=1)
  set(GRAN_TEST_MOVIE gran_test_movie)
endif()
gran_add_test(movie_encoder_test render/movie_encoder_test.cpp LIBS gran_render ${GRAN_TEST_MOVIE})
# server/sessions: the checkpoint store alone; the sessions themselves are
# tested through server/http, as clients use them.
gran_add_test(checkpoints_test sessions/checkpoints_test.cpp LIBS gran_sessions)
# server/http (the sessions are tested through it, as clients use them)
foreach(t http_server http_api http_stream analysis_api analysis_tasks session_build row_store phase_api sweep_api
          hostile
          session_persistence security)
  gran_add_test(${t}_test http/${t}_test.cpp LIBS gran_http)
endforeach()
gran_add_test(movie_api_test http/movie_api_test.cpp LIBS gran_http ${GRAN_TEST_MOVIE})
gran_add_test(frame_stream_test http/frame_stream_test.cpp LIBS gran_http JPEG::JPEG)
# server/cli
foreach(t cli_model cli_analyze reproduce plots)
  gran_add_test(${t}_test cli/${t}_test.cpp LIBS gran_cli)
endforeach()
# gransim sweep through the binary (and mpirun -np 2 when built with MPI).
gran_add_test(sweep_test cli/sweep_test.cpp LIBS gran_cli)
target_compile_definitions(sweep_test PRIVATE GRANSIM_EXE="$<TARGET_FILE:gransim>")
add_dependencies(sweep_test gransim)
if(GRAN_HAVE_MPI AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(sweep_test PRIVATE GRAN_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# Browser frontend: node's test runner, playwright-core from web/node_modules
# (scripts/common.sh runs npm ci there) and Debian's chromium. The end-to-end
# test reports SKIP only while granserve has no event-driven sessions.
find_program(GRAN_NODE node)
gran_require(GRAN_NODE "Node.js (for the browser tests)" nodejs)
add_test(NAME browser_physics
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/physics.test.mjs)
add_test(NAME browser_frontend
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/frontend.test.mjs)
add_test(NAME browser_analysis
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/analysis.test.mjs)
add_test(NAME browser_watch
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/watch.test.mjs)
add_test(NAME browser_docs
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/docs.test.mjs)
add_test(NAME browser_sweep
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/sweep.test.mjs)
add_test(NAME browser_charts
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/browser/charts.test.mjs)
# Faults of a real granserve process: SIGKILL mid-run, a full disk (a 2 MiB
# tmpfs, root only; skipped with the reason otherwise), a garbage data dir.
add_test(NAME fault_tests
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/fault/fault.test.mjs)
set_tests_properties(browser_physics browser_frontend browser_analysis browser_watch browser_docs browser_sweep browser_charts fault_tests
  PROPERTIES
  ENVIRONMENT "GRAN_SOURCE_DIR=${GRAN_SOURCE_DIR};GRANSERVE=$<TARGET_FILE:granserve>;GRAN_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts"
  SKIP_REGULAR_EXPRESSION "# SKIP" TIMEOUT 300)

# The Python client (python/) against a granserve its tests start, and the
# notebooks of docs/examples executed top to bottom (short runs): Debian's
# python3 with python3-requests, -pandas, -pytest, -matplotlib, -nbclient and
# -ipykernel (scripts/common.sh installs them), not a python3 earlier in PATH.
find_program(GRAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
gran_require(GRAN_PYTHON "Debian's python3 (for the Python client's tests)" python3)
add_test(NAME python_client
  COMMAND ${GRAN_PYTHON} -m pytest -q -p no:cacheprovider ${GRAN_SOURCE_DIR}/python/tests)
set_tests_properties(python_client PROPERTIES
  ENVIRONMENT "GRANSERVE=$<TARGET_FILE:granserve>" TIMEOUT 600)

# Benchmarks: report figures, never fail. Not in a sanitizer build, whose
# figures would mean nothing (and CI's sanitizer build is quicker without).
if(NOT GRAN_SANITIZE)
  add_executable(gran_bench
    bench/bench_main.cpp
    # benchmark sources
    bench/engine_bench.cpp
    bench/mean_field_bench.cpp
    bench/predict_bench.cpp
    bench/render_bench.cpp
    bench/server_bench.cpp
  )
  target_link_libraries(gran_bench PRIVATE gran_http benchmark::benchmark gran_warnings)
  target_compile_definitions(gran_bench PRIVATE GRAN_SOURCE_DIR="${GRAN_SOURCE_DIR}")
endif()
