add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE auvtune_io benchmark::benchmark)
target_compile_definitions(bench_engine PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_engine PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
