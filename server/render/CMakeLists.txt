# gran_render: disks and barrier drawn off-screen by OSMesa, encoded as PNG,
# with an optional caption.
# Captions: FreeType draws the glyphs, fontconfig finds the font.
add_library(gran_render STATIC renderer.cpp render_worker.cpp caption.cpp)
target_link_libraries(gran_render PUBLIC gran_edmd
  PRIVATE PkgConfig::OSMESA PkgConfig::FREETYPE PkgConfig::FONTCONFIG PNG::PNG
  Threads::Threads gran_warnings)
gran_layer(gran_render server/render ALLOW core/util core/edmd FORBID "httplib\\.h" "nlohmann/")
