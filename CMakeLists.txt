cmake_minimum_required(VERSION 3.25)
project(tempomesh VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TEMPOMESH_STRICT "Treat compiler warnings as errors" OFF)
option(TEMPOMESH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TEMPOMESH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TEMPOMESH_BUILD_BENCH "Build the Google Benchmark targets" ON)
set(TEMPOMESH_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real data sets used by data tests and benchmarks (skipped when absent)")

include(cmake/warnings.cmake)
include(cmake/dependencies.cmake)

add_subdirectory(src/tempomesh)
add_subdirectory(apps/tempomesh)

if(TEMPOMESH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEMPOMESH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
