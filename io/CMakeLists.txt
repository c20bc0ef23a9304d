# io/: the one place that knows file formats (namespace auvtune::io): the config schema, its
# loading and validation, results JSON, the CSV, atomic files, tables, the one JSON reader,
# where the shipped folders (config, dashboard, assets) are, and the Foxglove channels with the
# MCAP writer of the recordings.
add_library(auvtune_io STATIC
  config_json.cpp
  config_files.cpp
  data_dirs.cpp
  config_checks.cpp
  json_text.cpp
  results_json.cpp
  sample_columns.cpp
  csv_writer.cpp
  metrics_tables.cpp
  atomic_file.cpp
  foxglove/channels.cpp
  foxglove/schemas.cpp
  mcap_writer.cpp
  mcap_recording.cpp)
# Included as "io/config_json.hpp" from the project root.
target_include_directories(auvtune_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(auvtune_io PUBLIC auvtune_engine nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::ZSTD auvtune_version)  # (the recordings name the engine's version)
# The binary carries no source path (an installed one would find a stale tree, or none): the
# build folder names its source folder in this file instead, which data_dirs.cpp reads when no
# share/auvtune is beside the executable. It is never installed.
set(AUVTUNE_SOURCE_MARKER auvtune_source_dir.txt)
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/${AUVTUNE_SOURCE_MARKER} CONTENT "${PROJECT_SOURCE_DIR}\n")
target_compile_definitions(auvtune_io PRIVATE AUVTUNE_SOURCE_MARKER="${AUVTUNE_SOURCE_MARKER}")
