# gran_edmd: the event-driven engine of inelastic hard disks under a vibrated base.
add_library(gran_edmd STATIC
  config.cpp
  drive.cpp
  predict.cpp
  pair_scan.cpp
  collide.cpp
  event_queue.cpp
  cell_grid.cpp
  observers.cpp
  invariants.cpp
  state_io.cpp
  simulation.cpp
  initial_state.cpp
  simulation_state.cpp
)
if(GRAN_VALIDATE)
  if(NOT GRAN_VALIDATE_EVERY MATCHES "^[1-9][0-9]*$")
    message(FATAL_ERROR "GRAN_VALIDATE_EVERY = '${GRAN_VALIDATE_EVERY}': allowed a positive integer")
  endif()
  target_compile_definitions(gran_edmd PRIVATE GRAN_VALIDATE_EVERY=${GRAN_VALIDATE_EVERY})
endif()
# The pair kernel's lanes must round as disk_disk() does: no fused multiply-add.
set_source_files_properties(pair_scan.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
target_link_libraries(gran_edmd PUBLIC gran_util Eigen3::Eigen PRIVATE gran_warnings hwy::hwy)
gran_layer(gran_edmd core/edmd ALLOW core/util FORBID ${GRAN_CORE_FORBID})
