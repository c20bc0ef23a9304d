# server/: the live server and scripted experiments (namespace auvtune::server).
find_package(Threads REQUIRED)

# Experiments: validation, worker pool and crash-safe persistence; no sockets, so it is tested
# (and usable) without the HTTP layer.
add_library(auvtune_experiments STATIC
  store_ids.cpp
  experiment_request.cpp
  experiment_store.cpp
  sweep_store.cpp
  tune_store.cpp
  preset_store.cpp)
target_include_directories(auvtune_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_experiments PUBLIC auvtune_io auvtune_studies Threads::Threads)

# The live server: simulation thread, HTTP/WebSocket front (Boost.Beast, header-only).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json AUVTUNE_OPENAPI_JSON)
string(REPLACE "@OPENAPI_JSON@" "${AUVTUNE_OPENAPI_JSON}" AUVTUNE_OPENAPI_CPP_TEXT
       "#include \"openapi.hpp\"\n\nnamespace auvtune::server {\nconst char* openapi_document() {\n  return R\"OPENAPI_JSON(@OPENAPI_JSON@)OPENAPI_JSON\";\n}\n}  // namespace auvtune::server\n")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp CONTENT "${AUVTUNE_OPENAPI_CPP_TEXT}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)

add_library(auvtune_server STATIC
  live_sim.cpp
  analysis_request.cpp
  batch_json.cpp
  render_service.cpp
  http_server.cpp
  http/security.cpp
  http/responses.cpp
  http/static_files.cpp
  http/body.cpp
  http/router.cpp
  http/session.cpp
  routes/route_helpers.cpp
  routes/live_routes.cpp
  routes/experiment_routes.cpp
  routes/sweep_routes.cpp
  routes/tune_routes.cpp
  routes/preset_routes.cpp
  routes/picture_routes.cpp
  routes/analysis_routes.cpp
  routes/recording_routes.cpp
  live_recordings.cpp
  live_parameters.cpp
  foxglove/protocol.cpp
  foxglove/hub.cpp
  foxglove/session.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp)
target_include_directories(auvtune_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_server PUBLIC auvtune_experiments auvtune_report Boost::headers Threads::Threads)
target_compile_definitions(auvtune_server PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)

