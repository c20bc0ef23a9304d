# engine/: model, dynamics, controllers, contacts, metrics (namespace auvtune::engine). Nothing
# here knows about sockets or threads; io/ reads and writes files at the boundary.
add_library(auvtune_engine STATIC
  so3.cpp
  config.cpp
  dynamics.cpp
  controller.cpp
  pid_controller.cpp
  adaptive_controller.cpp
  setpoint_schedule.cpp
  tank_contacts.cpp
  simulation.cpp
  metrics.cpp
  runner.cpp)
target_include_directories(auvtune_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_engine PUBLIC Eigen3::Eigen PRIVATE PkgConfig::BULLET)

add_library(auvtune_io STATIC
  io/config_json.cpp
  io/json_text.cpp
  io/results_json.cpp
  io/csv_writer.cpp
  io/metrics_tables.cpp
  io/atomic_file.cpp)
target_link_libraries(auvtune_io PUBLIC auvtune_engine nlohmann_json::nlohmann_json)
target_compile_definitions(auvtune_io PRIVATE AUVTUNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# `auvtune run`, `compare` and `sweep`; the executable itself is built in server/, which adds
# `auvtune serve` on top.
# Sweeps and Monte-Carlo studies (issue 6): spec, expansion, runs on a thread pool, results files,
# shards. The one part of engine/ with threads; results are written with io/atomic_file.
find_package(Threads REQUIRED)
add_library(auvtune_sweep STATIC
  sweep/spec.cpp
  sweep/record.cpp
  sweep/results.cpp
  sweep/executor.cpp
  sweep/sweep_dir.cpp)
target_link_libraries(auvtune_sweep PUBLIC auvtune_io Threads::Threads)

add_library(auvtune_cli STATIC cli/commands.cpp cli/sweep_command.cpp)
target_include_directories(auvtune_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(auvtune_cli PUBLIC auvtune_io auvtune_sweep)

# The version string of reports and /api/health: the project version and the commit the build
# was configured from (re-run cmake to refresh it after a commit).
execute_process(COMMAND git describe --always --dirty --abbrev=10
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE AUVTUNE_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE AUVTUNE_GIT_RESULT)
if(NOT AUVTUNE_GIT_RESULT EQUAL 0 OR AUVTUNE_GIT_DESCRIBE STREQUAL "")
  set(AUVTUNE_GIT_DESCRIBE "unknown")
endif()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/version.cpp CONTENT
     "#include \"version.hpp\"\nnamespace auvtune::engine {\nconst char* engine_version() { return \"${PROJECT_VERSION} (git ${AUVTUNE_GIT_DESCRIBE})\"; }\n}\n")
add_library(auvtune_version STATIC ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_include_directories(auvtune_version PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
