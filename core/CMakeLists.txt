# granular_core: the physics. Links none of httplib, JSON, OpenGL.
add_library(granular_core STATIC
  # foundation
  config.cpp
  control_parameter.cpp
  # event-driven engine
  drive.cpp
  predict.cpp
  collide.cpp
  event_queue.cpp
  cell_grid.cpp
  observers.cpp
  invariants.cpp
  state_io.cpp
  simulation.cpp
  # mean-field model
  mean_field.cpp
  cvode_integrator.cpp
  mean_field_analysis.cpp
  phase_diagram.cpp
  # analysis
  chi_square.cpp
  distribu_analysis.cpp
  full_empty.cpp
  krouskop_talbot.cpp
  occupation_series.cpp
  profiles.cpp
  recorded_run.cpp
  regime.cpp
  residence.cpp
  scorecard.cpp
  spectrum.cpp
  velocity_fit.cpp
)
target_include_directories(granular_core PUBLIC "${PROJECT_SOURCE_DIR}")
target_compile_features(granular_core PUBLIC cxx_std_20)
target_link_libraries(granular_core
  PUBLIC Eigen3::Eigen Threads::Threads gran_sanitize
  PRIVATE gran_warnings PkgConfig::FFTW3 ${GRAN_FFTW3_THREADS}
  SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared)
