# engine/: the simulation core (namespace auvtune::engine): model and config structs, dynamics,
# controllers, schedule, contacts, metrics, the step. No files, no JSON, no threads, no clock:
# io/ reads and writes at the boundary, studies/ runs it many times, server/ paces it.
add_library(auvtune_engine STATIC
  so3.cpp
  config.cpp
  dynamics.cpp
  plant.cpp
  controller.cpp
  pid_controller.cpp
  adaptive_controller.cpp
  setpoint_schedule.cpp
  tank_contacts.cpp
  simulation.cpp
  metrics.cpp
  plant_metrics.cpp
  runner.cpp)
target_include_directories(auvtune_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_engine PUBLIC Eigen3::Eigen PRIVATE PkgConfig::BULLET)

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
