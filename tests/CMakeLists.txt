include(GoogleTest)

# One test binary per engine layer, mirroring the source files (STYLE.md 9).
set(AUVTUNE_TESTS
  test_so3
  test_dynamics
  test_controllers
  test_metrics
  test_reference_figures
  test_tank
  test_config
  test_json_text
  test_cli)

foreach(name IN LISTS AUVTUNE_TESTS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE auvtune_io GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    AUVTUNE_BINARY="$<TARGET_FILE:auvtune>"
    AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
# The experiment store persists and recovers without the HTTP layer.
add_executable(test_experiment_store test_experiment_store.cpp)
target_link_libraries(test_experiment_store PRIVATE auvtune_experiments GTest::gtest_main)
target_compile_definitions(test_experiment_store PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_experiment_store DISCOVERY_TIMEOUT 60)

# End to end: real sockets on loopback, the real binary (Debian's python3, standard library).
add_test(NAME server_e2e
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_server.py $<TARGET_FILE:auvtune>)
# Serial: its real-time figures should not share the two cores with other tests.
set_tests_properties(server_e2e PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
# A seeded, bounded fuzz of every route in the server's OpenAPI document, and of /ws.
add_test(NAME server_fuzz
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_fuzz.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_fuzz PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
# Hostile and careless input (issue 10): deep JSON, limits, budgets, cookie, full disk.
add_test(NAME server_e2e_hardening
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_hardening.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_e2e_hardening PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
add_dependencies(test_cli auvtune)

# Server layer: in-process tests of the live simulation and the route table.
foreach(name IN ITEMS test_live_sim test_server_routes test_render_service)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE auvtune_server GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()

# Sweeps: spec validation, determinism across shards and a kill, merge equality.
add_executable(test_sweep test_sweep.cpp)
target_link_libraries(test_sweep PRIVATE auvtune_studies GTest::gtest_main)
target_compile_definitions(test_sweep PRIVATE AUVTUNE_BINARY="$<TARGET_FILE:auvtune>"
                           AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_sweep auvtune)
gtest_discover_tests(test_sweep DISCOVERY_TIMEOUT 60)
# A real single-node Slurm cluster brought up by hand, an 8-task array, merged.
add_test(NAME sweep_slurm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.sh $<TARGET_FILE:auvtune>)
set_tests_properties(sweep_slurm PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Web dashboard: unit tests (Vitest) and the browser end-to-end test (web/dist from setup_web.sh).
add_test(NAME web_unit COMMAND npm --prefix ${PROJECT_SOURCE_DIR}/web test)
add_test(NAME web_e2e COMMAND node ${PROJECT_SOURCE_DIR}/tests/web/e2e.mjs $<TARGET_FILE:auvtune>)
set_tests_properties(web_unit PROPERTIES TIMEOUT 120)
set_tests_properties(web_e2e PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE
  ENVIRONMENT "AUVTUNE_WEB_ARTIFACTS=${PROJECT_BINARY_DIR}/web-artifacts")

# Scene images and figures (issue 5).
add_subdirectory(render)
