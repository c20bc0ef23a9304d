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
