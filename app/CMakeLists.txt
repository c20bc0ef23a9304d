# app/: the `auvtune` executable (namespace auvtune::app): main, one file per command, the usage
# text and the one mapping of errors to exit codes. Everything below it is a library.
add_library(auvtune_app STATIC
  commands.cpp
  sweep_command.cpp
  report_command.cpp
  serve_command.cpp)
target_include_directories(auvtune_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_app PUBLIC auvtune_io auvtune_studies auvtune_report auvtune_server)
target_compile_definitions(auvtune_app PRIVATE AUVTUNE_WEB_DIR="${PROJECT_SOURCE_DIR}/web")

add_executable(auvtune main.cpp)
target_link_libraries(auvtune PRIVATE auvtune_app)
set_target_properties(auvtune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
