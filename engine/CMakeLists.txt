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

add_executable(auvtune cli/main.cpp cli/commands.cpp)
target_link_libraries(auvtune PRIVATE auvtune_io)
set_target_properties(auvtune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
