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
  io/results_json.cpp
  io/csv_writer.cpp)
target_link_libraries(auvtune_io PUBLIC auvtune_engine nlohmann_json::nlohmann_json)
target_compile_definitions(auvtune_io PRIVATE AUVTUNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# `auvtune run` and `auvtune compare`; the executable itself is built in server/, which adds
# `auvtune serve` on top.
add_library(auvtune_cli STATIC cli/commands.cpp)
target_include_directories(auvtune_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(auvtune_cli PUBLIC auvtune_io)
