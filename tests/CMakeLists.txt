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

# foundation
gran_add_test(control_parameter_test control_parameter_test.cpp LIBS granular_core)
gran_add_test(config_test config_test.cpp LIBS granular_core)
gran_add_test(config_json_test config_json_test.cpp LIBS granserve_lib)
gran_add_test(json_path_test json_path_test.cpp LIBS granserve_lib)
gran_add_test(presets_test presets_test.cpp LIBS granserve_lib)
gran_add_test(http_server_test http_server_test.cpp LIBS granserve_lib)
gran_add_test(cli_model_test cli_model_test.cpp LIBS granserve_lib)
# event-driven engine
gran_add_test(event_queue_test event_queue_test.cpp LIBS granular_core)
gran_add_test(simulation_test simulation_test.cpp LIBS granular_core)
gran_add_test(state_io_test state_io_test.cpp LIBS granular_core)
gran_add_test(observers_test observers_test.cpp LIBS granular_core)
gran_add_test(kinetic_theory_test kinetic_theory_test.cpp LIBS granular_core)
gran_add_test(invariants_test invariants_test.cpp LIBS granserve_lib)
gran_add_test(panels4_test panels4_test.cpp LIBS granserve_lib)
gran_add_test(predict_test predict_test.cpp LIBS granular_core)
gran_add_test(drive_test drive_test.cpp LIBS granular_core)
gran_add_test(collide_test collide_test.cpp LIBS granular_core)
gran_add_test(base_law_test base_law_test.cpp LIBS granular_core)
# mean-field model
gran_add_test(mean_field_test mean_field_test.cpp LIBS granular_core)
gran_add_test(cvode_integrator_test cvode_integrator_test.cpp LIBS granular_core)
gran_add_test(mean_field_analysis_test mean_field_analysis_test.cpp LIBS granular_core)
gran_add_test(phase_diagram_test phase_diagram_test.cpp LIBS granular_core)
gran_add_test(mean_field_json_test mean_field_json_test.cpp LIBS granserve_lib)
# sessions, rendering
gran_add_test(renderer_test renderer_test.cpp LIBS granserve_lib)
gran_add_test(http_api_test http_api_test.cpp LIBS granserve_lib)
gran_add_test(http_stream_test http_stream_test.cpp LIBS granserve_lib)
gran_add_test(analysis_api_test analysis_api_test.cpp LIBS granserve_lib)
gran_add_test(phase_api_test phase_api_test.cpp LIBS granserve_lib)
gran_add_test(session_persistence_test session_persistence_test.cpp LIBS granserve_lib)
gran_add_test(hostile_test hostile_test.cpp LIBS granserve_lib)
# analysis
gran_add_test(residence_test residence_test.cpp LIBS granular_core)
gran_add_test(spectrum_test spectrum_test.cpp LIBS granular_core PkgConfig::FFTW3)
gran_add_test(velocity_fit_test velocity_fit_test.cpp LIBS granular_core)
gran_add_test(krouskop_talbot_test krouskop_talbot_test.cpp LIBS granular_core)
gran_add_test(regime_test regime_test.cpp LIBS granular_core)
gran_add_test(scorecard_test scorecard_test.cpp LIBS granular_core)
gran_add_test(profiles_test profiles_test.cpp LIBS granular_core)
gran_add_test(timeseries_io_test timeseries_io_test.cpp LIBS granserve_lib)
# reproduction
gran_add_test(reproduce_test reproduce_test.cpp LIBS granserve_lib)
gran_add_test(plots_test plots_test.cpp LIBS granserve_lib)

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
# Faults of a real granserve process: SIGKILL mid-run, a full disk (a 2 MiB
# tmpfs, root only; skipped with the reason otherwise), a garbage data dir.
add_test(NAME fault_tests
  COMMAND ${GRAN_NODE} --test --test-reporter=tap ${GRAN_SOURCE_DIR}/tests/fault/fault.test.mjs)
set_tests_properties(browser_physics browser_frontend browser_analysis fault_tests PROPERTIES
  ENVIRONMENT "GRAN_SOURCE_DIR=${GRAN_SOURCE_DIR};GRANSERVE=$<TARGET_FILE:granserve>;GRAN_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts"
  SKIP_REGULAR_EXPRESSION "# SKIP" TIMEOUT 300)

# Benchmarks: report figures, never fail.
add_executable(gran_bench
  bench/bench_main.cpp
  # benchmark sources
  bench/engine_bench.cpp
  bench/mean_field_bench.cpp
  bench/predict_bench.cpp
  bench/render_bench.cpp
  bench/server_bench.cpp
)
target_link_libraries(gran_bench PRIVATE granserve_lib benchmark::benchmark gran_warnings)
target_compile_definitions(gran_bench PRIVATE GRAN_SOURCE_DIR="${GRAN_SOURCE_DIR}")
