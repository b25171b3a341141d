# The server side, one library per folder (docs/architecture.md):
#   io        JSON and file codecs of core's results; no HTTP, no OpenGL
#   render    the OSMesa renderer and its worker thread; the movie encoder
#   sessions  row store, session worker and state machine, manager, phase jobs
#   http      router, routes per resource, stream, options; granserve
#   cli       gransim's commands, cli/reproduce the paper's figures; gransim
# cmake/layers.cmake fails the build of a folder that includes a header from
# a floor it may not use: io <- render, sessions <- http; io <- cli.
set(GRAN_IO_FORBID "httplib\\.h" "^GL/" "png\\.h" "^libav" "^libsw")
# libav (the movie encoder) only in server/render/movie_encoder.cpp.
set(GRAN_LIBAV_FORBID "^libav" "^libsw")
add_subdirectory(io)
add_subdirectory(sweep)
add_subdirectory(render)
add_subdirectory(sessions)
add_subdirectory(http)
add_subdirectory(cli)
