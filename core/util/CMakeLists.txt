# gran_util: the one number format, the one "never" time, the one thread pool,
# the cancellation of long computations (task.h).
add_library(gran_util INTERFACE)
target_include_directories(gran_util INTERFACE "${PROJECT_SOURCE_DIR}")
target_compile_features(gran_util INTERFACE cxx_std_20)
target_link_libraries(gran_util INTERFACE Threads::Threads gran_sanitize)
add_custom_target(gran_util_sources SOURCES fast_floor.h format.h never.h parallel.h task.h)
gran_layer(gran_util_sources core/util FORBID ${GRAN_CORE_FORBID})
