# Scene renderer (OSMesa): the tank and the vehicle drawn off-screen. So far the vehicle mesh
# loader.
add_library(auvtune_scene STATIC obj_mesh.cpp)
target_include_directories(auvtune_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_scene PUBLIC auvtune_image auvtune_engine)
