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
target_link_libraries(gran_edmd PUBLIC gran_util Eigen3::Eigen PRIVATE gran_warnings)
gran_layer(gran_edmd core/edmd ALLOW core/util FORBID ${GRAN_CORE_FORBID})
