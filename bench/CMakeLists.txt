add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE auvtune_io benchmark::benchmark)
target_compile_definitions(bench_engine PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_engine PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The paper's figures (render/plot): each figure on two 50 s runs, PNG encoding, the report's
# plot part end to end.
add_executable(bench_plot bench_plot.cpp)
target_link_libraries(bench_plot PRIVATE auvtune_plot auvtune_io benchmark::benchmark)
target_compile_definitions(bench_plot PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_plot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# Scene pictures (OSMesa): render, PNG encoding and the two together.
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE auvtune_scene benchmark::benchmark)
set_target_properties(bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
