cmake_minimum_required(VERSION 3.25)
project(auvtune VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  # The engine is benchmarked and swept; an unoptimised build is never what a user wants.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)

find_package(PkgConfig REQUIRED)
# Debian's BulletConfig.cmake points at the single-precision build and is broken here; the
# double-precision libraries are only reachable through pkg-config.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
# The MCAP recordings' chunk compression (issue 15), Debian's libzstd-dev.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
# Beast and Asio are header-only in Debian's libboost1.81-dev.
find_package(Boost 1.81 REQUIRED CONFIG)

add_subdirectory(engine)
add_subdirectory(io)
add_subdirectory(studies)
add_subdirectory(render)
add_subdirectory(server)
add_subdirectory(app)
# What `cmake --install` and cpack ship (issue 18). cpack installs what is built and does not
# build every test and benchmark first (its preinstall step would, by default).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
add_subdirectory(package)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()
