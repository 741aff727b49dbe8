cmake_minimum_required(VERSION 3.22)
project(imualign VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IMUALIGN_BUILD_TESTS "Build the test suite" ON)
option(IMUALIGN_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
option(IMUALIGN_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI)" OFF)
option(IMUALIGN_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (needs clang; see scripts/fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/lib/cmake)
include(ImualignDependencies)
include(ImualignTargets)
include(ImualignFuzzing)

# A static or object library needs only the headers of the libraries it links, not their archives: without this,
# the build compiles no file of a stage until every stage below it is built, and the ten stages' chain kept one of
# the two cores idle for much of a clean build (BENCHMARKS.md, "Round 2, fifth part"). Only executables wait.
set(CMAKE_OPTIMIZE_DEPENDENCIES ON)

add_subdirectory(lib/imualign)
add_subdirectory(apps/imualign)

if(IMUALIGN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IMUALIGN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(IMUALIGN_FUZZING_ENABLED)
  add_subdirectory(tests/fuzz)
endif()

include(ImualignInstall)
