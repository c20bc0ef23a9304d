# Render tests: scene/ and plot/ add their own binaries here.

# Scene (OSMesa): pictures of the tank and vehicle, the camera maths, the OBJ loader, the
# golden image (golden/scene_iso.png; AUVTUNE_UPDATE_GOLDEN=1 rewrites it, see test_scene.cpp).
add_executable(test_scene test_scene.cpp)
target_link_libraries(test_scene PRIVATE auvtune_scene GTest::gtest_main)
target_compile_definitions(test_scene PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The prefix lets `ctest -R scene` pick these out.
gtest_discover_tests(test_scene TEST_PREFIX "scene:" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
