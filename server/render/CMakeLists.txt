# gran_render: disks and barrier drawn off-screen by OSMesa, encoded as PNG,
# with an optional caption; movies of RGB frames through libavcodec when it
# was found (GRAN_HAVE_LIBAV).
# Frames of the stream: libjpeg(-turbo).
# Captions: FreeType draws the glyphs, fontconfig finds the font.
add_library(gran_render STATIC renderer.cpp render_worker.cpp caption.cpp movie_encoder.cpp jpeg.cpp)
target_link_libraries(gran_render PUBLIC gran_edmd
  PRIVATE PkgConfig::OSMESA PkgConfig::FREETYPE PkgConfig::FONTCONFIG PNG::PNG JPEG::JPEG
  Threads::Threads gran_warnings)
if(GRAN_HAVE_LIBAV)
  target_link_libraries(gran_render PRIVATE PkgConfig::LIBAV)
  set_source_files_properties(movie_encoder.cpp PROPERTIES COMPILE_DEFINITIONS GRAN_HAVE_LIBAV=1)
endif()
gran_layer(gran_render server/render ALLOW core/util core/edmd FORBID "httplib\\.h" "nlohmann/")
