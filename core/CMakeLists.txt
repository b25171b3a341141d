# The physics, one library per folder (docs/architecture.md). None links
# httplib, JSON, OpenGL or libav; cmake/layers.cmake fails the build of a folder
# that includes a header from a floor above it:
#   util  <-  edmd  <-  meanfield, analysis
# (meanfield reads edmd's SimConfig mixture; analysis reads its sample and
# observable types and drives a Simulation in recorded_run).
set(GRAN_CORE_FORBID "nlohmann/" "httplib\\.h" "^GL/" "png\\.h" "^libav" "^libsw")
add_subdirectory(util)
add_subdirectory(edmd)
add_subdirectory(meanfield)
add_subdirectory(analysis)

# Everything of core/, for the server side.
add_library(granular_core INTERFACE)
target_link_libraries(granular_core INTERFACE gran_edmd gran_meanfield gran_analysis)
