# io/: the one place that knows file formats (namespace auvtune::io): the config schema, its
# loading and validation, results JSON, the CSV, atomic files, tables, and the one JSON reader.
add_library(auvtune_io STATIC
  config_json.cpp
  config_files.cpp
  config_checks.cpp
  json_text.cpp
  results_json.cpp
  sample_columns.cpp
  csv_writer.cpp
  metrics_tables.cpp
  atomic_file.cpp)
# Included as "io/config_json.hpp" from the project root.
target_include_directories(auvtune_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(auvtune_io PUBLIC auvtune_engine nlohmann_json::nlohmann_json)
target_compile_definitions(auvtune_io PRIVATE AUVTUNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
