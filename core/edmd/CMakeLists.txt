# gran_edmd: the event-driven engine of inelastic hard disks under a vibrated base.
add_library(gran_edmd STATIC
  config.cpp
  drive.cpp
  predict.cpp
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
target_link_libraries(gran_edmd PUBLIC gran_util Eigen3::Eigen PRIVATE gran_warnings)
gran_layer(gran_edmd core/edmd ALLOW core/util FORBID ${GRAN_CORE_FORBID})
