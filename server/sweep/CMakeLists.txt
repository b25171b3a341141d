# gran_sweep: the run loop of gransim run and a parameter sweep's plan, point
# run and record, shared by gransim sweep (server/cli) and granserve's
# /api/sweeps (server/sessions). Neither HTTP nor MPI.
add_library(gran_sweep STATIC
  run_loop.cpp
  sweep_plan.cpp
)
target_link_libraries(gran_sweep PUBLIC gran_io granular_core PRIVATE gran_warnings)
gran_layer(gran_sweep server/sweep ALLOW core/util core/edmd core/meanfield core/analysis
  server/io FORBID ${GRAN_IO_FORBID})
