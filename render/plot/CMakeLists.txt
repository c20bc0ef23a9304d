# Paper figures (Figs. 5-7) on the CPU: anti-aliased lines into render::Image, text by FreeType
# with DejaVu Sans. No display and no GL.
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)

add_library(auvtune_plot STATIC
  font.cpp
  raster.cpp
  axis.cpp
  trace.cpp
  plant_trace.cpp
  figure.cpp
  plot.cpp
  chart.cpp)
target_link_libraries(auvtune_plot PUBLIC auvtune_image auvtune_engine PRIVATE PkgConfig::FREETYPE)
