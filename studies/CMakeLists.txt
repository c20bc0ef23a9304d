# studies/: batch work over many runs (namespace auvtune::studies): sweeps and Monte-Carlo
# studies (spec, expansion, the executor's thread pool, results files, shards, the Slurm
# script) and the tuner (spec, evaluation on a thread pool, NLopt). The thread pools of batch
# work live here, never in engine/.
find_package(Threads REQUIRED)
# NLopt (Debian libnlopt-cxx-dev): the optimisers of `auvtune tune`. Its CRS2, ISRES, BOBYQA,
# SBPLX and COBYLA are well-tested implementations of published methods; writing one by hand
# would be a worse version of the same thing.
# analysis/: the linear analysis of `auvtune analyze` (the Jacobian of the engine's own step,
# poles, loop transfers and margins, the frequency response measured by injection).
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx)
add_library(auvtune_studies STATIC
  spec_fields.cpp
  line_log.cpp
  thread_pool.cpp
  sweep/spec.cpp
  sweep/record.cpp
  sweep/results.cpp
  sweep/executor.cpp
  sweep/sweep_dir.cpp
  tune/spec.cpp
  tune/evaluate.cpp
  tune/tuner.cpp
  analysis/loop_coordinates.cpp
  analysis/linearize.cpp
  analysis/margins.cpp
  analysis/operating_point.cpp
  analysis/injection.cpp
  analysis/analysis.cpp)
target_include_directories(auvtune_studies PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(auvtune_studies PUBLIC auvtune_io Threads::Threads PkgConfig::NLOPT)
