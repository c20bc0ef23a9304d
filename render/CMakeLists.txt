# render/: pictures of a run without a display (issue 5), namespace auvtune::render. image.*
# is RGBA + PNG; scene/ draws the tank and vehicle with OSMesa; plot/ draws the paper's figures
# on the CPU with FreeType text. The engine never depends on this layer.
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)

add_library(auvtune_image STATIC image.cpp)
target_include_directories(auvtune_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_image PUBLIC auvtune_io PRIVATE PkgConfig::PNG)

add_subdirectory(scene)
add_subdirectory(plot)
add_subdirectory(report)
