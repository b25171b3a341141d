# gran_layer(TARGET DIR ALLOW folder... FORBID regex...): before TARGET builds,
# cmake/check_layers.cmake checks that the sources of DIR include project
# headers only from DIR and the ALLOW folders, and no system header matching
# a FORBID regex. A folder reaching up a floor fails the build.
function(gran_layer target dir)
  cmake_parse_arguments(ARG "" "" "ALLOW;FORBID" ${ARGN})
  string(REPLACE "/" "_" name "${dir}")
  # Lists travel as "a|b": a ';' in a COMMAND argument would split it.
  string(REPLACE ";" "|" allow "${ARG_ALLOW}")
  string(REPLACE ";" "|" forbid "${ARG_FORBID}")
  add_custom_target(gran_layer_${name}
    COMMAND ${CMAKE_COMMAND} "-DROOT=${PROJECT_SOURCE_DIR}" "-DDIR=${dir}"
            "-DALLOWED=${allow}" "-DFORBIDDEN=${forbid}"
            -P "${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake"
    COMMENT "Checking the includes of ${dir}" VERBATIM)
  add_dependencies(${target} gran_layer_${name})
endfunction()
