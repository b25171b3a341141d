# gran_meanfield: the paper's eight ODEs, CVODE, fixed points, stability, phase diagrams.
add_library(gran_meanfield STATIC
  mean_field.cpp
  cvode_integrator.cpp
  mean_field_analysis.cpp
  phase_diagram.cpp
)
target_link_libraries(gran_meanfield PUBLIC gran_edmd gran_util Eigen3::Eigen
  PRIVATE gran_warnings SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared)
gran_layer(gran_meanfield core/meanfield ALLOW core/util core/edmd FORBID ${GRAN_CORE_FORBID})
