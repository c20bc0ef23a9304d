# tests/ mirrors the layers (STYLE.md 9): one folder per source folder, one binary per file.
include(GoogleTest)

# A gtest binary from LAYER/NAME.cpp linked to LIBS; it may run the built `auvtune`.
function(auvtune_gtest layer name)
  add_executable(${name} ${layer}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    AUVTUNE_BINARY="$<TARGET_FILE:auvtune>"
    AUVTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# engine/: closed forms, the paper's figures, contacts, metrics on signals with known answers.
foreach(name IN ITEMS test_so3 test_dynamics test_controllers test_metrics test_reference_figures test_tank test_plant)
  auvtune_gtest(engine ${name} auvtune_io)
endforeach()

# io/: the config schema and files, the one JSON reader.
auvtune_gtest(io test_config auvtune_io)
auvtune_gtest(io test_json_text auvtune_io)
# The Foxglove channel catalogue: schemas, and messages that read back as the engine's doubles.
auvtune_gtest(io test_foxglove_channels auvtune_io)
# The MCAP writer read back by the spec's record layout (zstd to decompress its chunks; zlib's
# crc32, Debian's zlib1g-dev, as the reference for the writer's own CRC-32).
find_package(ZLIB REQUIRED)
auvtune_gtest(io test_mcap_writer auvtune_io PkgConfig::ZSTD ZLIB::ZLIB)

# studies/: sweeps (spec, determinism across shards and a kill, merge equality), and a real
# single-node Slurm cluster brought up by hand, an 8-task array, merged.
auvtune_gtest(studies test_sweep auvtune_studies)
add_dependencies(test_sweep auvtune)
# The tuner: spec validation, aggregates, and real small tunes (reproduction, threads, resume,
# constraints, common random numbers, a Pareto front).
auvtune_gtest(studies test_tune auvtune_studies)
# Linear analysis against closed forms: roots, the exact discretisation, margins, a delay, the
# frequency response measured on the engine.
auvtune_gtest(studies test_analysis auvtune_studies)
add_test(NAME sweep_slurm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/studies/slurm/test_slurm.sh $<TARGET_FILE:auvtune>)
set_tests_properties(sweep_slurm PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# render/: scene images, figures, reports.
add_subdirectory(render)

# server/: the experiment store without the HTTP layer, the live simulation, the route table,
# the renderer cache; then end to end with real sockets on loopback and the real binary
# (Debian's python3, standard library).
auvtune_gtest(server test_experiment_store auvtune_experiments)
foreach(name IN ITEMS test_live_sim test_server_routes test_render_service)
  auvtune_gtest(server ${name} auvtune_server)
endforeach()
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
# MCAP recordings over REST (issue 15): an experiment's run.mcap, the live recording's start,
# stop and files, and what a kill -9 leaves of it.
add_test(NAME server_e2e_mcap
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_mcap_routes.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_e2e_mcap PROPERTIES TIMEOUT 300)
# The Foxglove endpoint's answers to malformed messages (issue 15): statuses, service call
# failures, the size limits, the upgrade's refusals; the connection and the server go on.
add_test(NAME server_e2e_foxglove
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_foxglove_ws.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_e2e_foxglove PROPERTIES TIMEOUT 300)
# Tunes over REST (issue 13): small real tunes, their events, cancel, bad specs, resume.
add_test(NAME server_e2e_tunes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_tunes.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_e2e_tunes PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
add_test(NAME server_e2e_workflow
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_workflow.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_e2e_workflow PROPERTIES TIMEOUT 120)
# GET /api/analysis (issue 14): the poles against the closed form, gain changes, bad queries,
# the live simulation stepping on while an analysis runs.
add_test(NAME server_e2e_analysis
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/test_analysis.py $<TARGET_FILE:auvtune>)
set_tests_properties(server_e2e_analysis PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# app/: the commands as a user runs them.
auvtune_gtest(app test_cli auvtune_io)
add_dependencies(test_cli auvtune)
add_test(NAME app_plant_cli
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/app/test_plant_cli.py $<TARGET_FILE:auvtune>)
set_tests_properties(app_plant_cli PROPERTIES TIMEOUT 300)
add_test(NAME app_tune_cli
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/app/test_tune_cli.py $<TARGET_FILE:auvtune>)
set_tests_properties(app_tune_cli PROPERTIES TIMEOUT 300)
add_test(NAME app_analyze_cli
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/app/test_analyze_cli.py $<TARGET_FILE:auvtune>)
set_tests_properties(app_analyze_cli PROPERTIES TIMEOUT 300)

# mcap/: the MCAP recordings read by Foxglove's own readers (@mcap/core, @mcap/support; their
# node_modules from setup_web.sh's npm ci): CRCs, channels, counts and attitudes against the CSV.
add_test(NAME mcap_foxglove_readers
         COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/mcap/check_mcap.mjs $<TARGET_FILE:auvtune>)
set_tests_properties(mcap_foxglove_readers PROPERTIES TIMEOUT 300)
# foxglove_ws/: the Foxglove WebSocket endpoint driven by Foxglove's own client
# (@foxglove/ws-protocol's FoxgloveClient over `ws`; node_modules from setup_web.sh's npm ci):
# serverInfo, channels, 2 s of state in simulated time, parameters, services, the guards.
add_test(NAME foxglove_ws_client
         COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_ws/check_foxglove_ws.mjs $<TARGET_FILE:auvtune>)
set_tests_properties(foxglove_ws_client PROPERTIES TIMEOUT 300)

# web/: unit tests (Vitest) and the browser end-to-end test (web/dist from setup_web.sh).
add_test(NAME web_unit COMMAND npm --prefix ${PROJECT_SOURCE_DIR}/web test)
add_test(NAME web_e2e COMMAND node ${PROJECT_SOURCE_DIR}/tests/web/e2e.mjs $<TARGET_FILE:auvtune>)
set_tests_properties(web_unit PROPERTIES TIMEOUT 120)
# 420 s: its 26 checks took 227 to 330 s on a machine loaded by other builds (load 13 to 20 on 2
# cores), in main's build as in issue 16's; an idle machine needs far less.
set_tests_properties(web_e2e PROPERTIES TIMEOUT 420 RUN_SERIAL TRUE
  ENVIRONMENT "AUVTUNE_WEB_ARTIFACTS=${PROJECT_BINARY_DIR}/web-artifacts")
# The layout and polish of issue 16: first screen at 1280x800, a 414 px phone, shortcuts, theme,
# axes, the health badge, PNG export (a server of its own, stopped for a moment on purpose).
add_test(NAME web_e2e_layout COMMAND node ${PROJECT_SOURCE_DIR}/tests/web/e2e_layout.mjs $<TARGET_FILE:auvtune>)
set_tests_properties(web_e2e_layout PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
  ENVIRONMENT "AUVTUNE_WEB_ARTIFACTS=${PROJECT_BINARY_DIR}/web-artifacts")
# The tuning workflow of issue 16 (Compare, Sweeps, presets, the end, the event log).
add_test(NAME web_e2e_workflow COMMAND node ${PROJECT_SOURCE_DIR}/tests/web/e2e_workflow.mjs $<TARGET_FILE:auvtune>)
set_tests_properties(web_e2e_workflow PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
  ENVIRONMENT "AUVTUNE_WEB_ARTIFACTS=${PROJECT_BINARY_DIR}/web-artifacts")

# install/: `cmake --install` into a temporary prefix, and the .deb unpacked into a temporary
# folder, each run from outside the checkout against the build binary (issue 18). One lock: both
# run the build folder's install script, which writes its install_manifest.txt.
foreach(mode IN ITEMS prefix deb)
  add_test(NAME install_${mode}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.py ${mode}
                   ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_${mode} PROPERTIES TIMEOUT 120 RESOURCE_LOCK auvtune_install)
endforeach()
