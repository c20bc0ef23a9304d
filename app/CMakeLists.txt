# app/: the `auvtune` executable (namespace auvtune::app): main, one file per command, the usage
# text and the one mapping of errors to exit codes. Everything below it is a library.
# CLI11 (Debian's libcli11-dev, header-only): subcommands, --help on each, and a flag that lacks
# its value, so none of the commands keeps an argument loop of its own.
find_package(CLI11 2.1 REQUIRED CONFIG)
add_library(auvtune_app STATIC
  cli.cpp
  usage.cpp
  run_common.cpp
  run_command.cpp
  compare_command.cpp
  sweep_command.cpp
  tune_command.cpp
  analyze_command.cpp
  picture_options.cpp
  snapshot_command.cpp
  report_command.cpp
  serve_command.cpp)
target_include_directories(auvtune_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_app PUBLIC auvtune_io auvtune_studies auvtune_report auvtune_server CLI11::CLI11)

add_executable(auvtune main.cpp)
target_link_libraries(auvtune PRIVATE auvtune_app auvtune_version)
set_target_properties(auvtune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# bin/, beside share/auvtune where it finds its folders (package/CMakeLists.txt).
install(TARGETS auvtune RUNTIME DESTINATION bin)
