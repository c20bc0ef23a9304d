# Scene renderer (OSMesa): the tank and the vehicle drawn off-screen with OpenGL 3.3 core on
# Mesa's llvmpipe, so pictures can be made on a headless machine (DISPLAY unset).
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

add_library(auvtune_scene STATIC
  obj_mesh.cpp
  gl_api.cpp
  osmesa_context.cpp
  camera.cpp
  scene_geometry.cpp
  scene_renderer.cpp)
target_include_directories(auvtune_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_scene PUBLIC auvtune_image auvtune_engine PRIVATE PkgConfig::OSMESA)
