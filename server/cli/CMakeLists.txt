# gran_cli: gransim's commands (run, analyze, meanfield, phase, reproduce, sweep).
# It links neither httplib nor OSMesa: reproduce draws with gnuplot.
add_library(gran_cli STATIC
  cli_args.cpp
  cli_model.cpp
  cli_run.cpp
  cli_meanfield.cpp
  cli_phase.cpp
  cli_analyze.cpp
  cli_reproduce.cpp
  cli_sweep.cpp
  sweep.cpp
  sweep_mpi.cpp
  reproduce/reproduce.cpp
  reproduce/figure_table.cpp
  reproduce/reproduce_runs.cpp
  reproduce/reproduce_figures.cpp
  reproduce/reproduce_report.cpp
  reproduce/ed_phase.cpp
  reproduce/fidelity_study.cpp
  reproduce/reproduce_claims.cpp
  reproduce/plots.cpp
  reproduce/reproduce_sweep.cpp
)
target_link_libraries(gran_cli PUBLIC gran_sweep gran_io granular_core PRIVATE gran_warnings)
# gransim sweep under mpirun / srun when Debian's OpenMPI was found
# (GRAN_HAVE_MPI, top-level CMakeLists.txt); without it, local threads only.
if(GRAN_HAVE_MPI)
  target_link_libraries(gran_cli PRIVATE MPI::MPI_CXX)
  target_compile_definitions(gran_cli PRIVATE GRAN_HAVE_MPI=1)
endif()
gran_layer(gran_cli server/cli ALLOW core/util core/edmd core/meanfield core/analysis
  server/io server/sweep server/cli/reproduce FORBID ${GRAN_IO_FORBID})

add_executable(gransim gransim_main.cpp)
target_link_libraries(gransim PRIVATE gran_cli gran_warnings)
# build/server/gransim, as the README says.
set_target_properties(gransim PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/server")
