# Render tests: scene/ and plot/ add their own binaries here.

# Plots (FreeType)
# The paper's figures: geometry, text, curves where the samples say, bad input. Example PNGs of
# the paper runs land in plots/ next to the binary.
include(GoogleTest)
add_executable(test_plot test_plot.cpp)
target_link_libraries(test_plot PRIVATE auvtune_plot auvtune_io GTest::gtest_main)
target_compile_definitions(test_plot PRIVATE
  AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AUVTUNE_PLOT_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/plots")
# The prefix lets `ctest -R plot` select these.
gtest_discover_tests(test_plot TEST_PREFIX "plot." DISCOVERY_TIMEOUT 60)

# Scene (OSMesa): pictures of the tank and vehicle, the camera maths, the OBJ loader, the
# golden image (golden/scene_iso.png; AUVTUNE_UPDATE_GOLDEN=1 rewrites it, see test_scene.cpp).
add_executable(test_scene test_scene.cpp)
target_link_libraries(test_scene PRIVATE auvtune_scene GTest::gtest_main)
target_compile_definitions(test_scene PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The prefix lets `ctest -R scene` pick these out.
gtest_discover_tests(test_scene TEST_PREFIX "scene:" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Reports and snapshots: frames of a captured run, the report folder and page, and the
# `snapshot` and `report` commands run with DISPLAY unset.
add_executable(test_report test_report.cpp)
target_link_libraries(test_report PRIVATE auvtune_report GTest::gtest_main)
target_compile_definitions(test_report PRIVATE AUVTUNE_BINARY="$<TARGET_FILE:auvtune>"
                           AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_report auvtune)
gtest_discover_tests(test_report TEST_PREFIX "report:" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The paper report, made headlessly as CI's artifact: build/artifacts/paper-report/index.html.
add_test(NAME paper_report_artifact
         COMMAND env -u DISPLAY $<TARGET_FILE:auvtune> report --scenario paper-table4
                 --out ${PROJECT_BINARY_DIR}/artifacts/paper-report)
set_tests_properties(paper_report_artifact PROPERTIES TIMEOUT 120)
