# studies/: batch work over many runs (namespace auvtune::studies): sweeps and Monte-Carlo
# studies (spec, expansion, the executor's thread pool, results files, shards, the Slurm
# script). The thread pools of batch work live here, never in engine/.
find_package(Threads REQUIRED)
add_library(auvtune_studies STATIC
  spec_fields.cpp
  line_log.cpp
  sweep/spec.cpp
  sweep/record.cpp
  sweep/results.cpp
  sweep/executor.cpp
  sweep/sweep_dir.cpp)
target_include_directories(auvtune_studies PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(auvtune_studies PUBLIC auvtune_io Threads::Threads)
