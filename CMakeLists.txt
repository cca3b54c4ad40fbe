cmake_minimum_required(VERSION 3.25)
project(tempomesh VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

# A project that includes tempomesh (add_subdirectory, FetchContent) gets the
# libraries only: tests, benchmarks and the CLI default to off there.
option(TEMPOMESH_STRICT "Treat compiler warnings as errors" OFF)
option(TEMPOMESH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TEMPOMESH_BUILD_APPS "Build the tempomesh command line" ${PROJECT_IS_TOP_LEVEL})
option(TEMPOMESH_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(TEMPOMESH_BUILD_BENCH "Build the Google Benchmark targets" ${PROJECT_IS_TOP_LEVEL})
set(TEMPOMESH_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real data sets used by data tests and benchmarks (skipped when absent)")
if(TEMPOMESH_BUILD_TESTS AND NOT TEMPOMESH_BUILD_APPS)
  message(FATAL_ERROR "TEMPOMESH_BUILD_TESTS needs TEMPOMESH_BUILD_APPS (the CLI tests run the tempomesh binary)")
endif()

include(cmake/warnings.cmake)
include(cmake/dependencies.cmake)

add_subdirectory(src/tempomesh)
if(TEMPOMESH_BUILD_APPS)
  add_subdirectory(apps/tempomesh)
endif()

if(TEMPOMESH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEMPOMESH_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# --- the installed package: find_package(tempomesh CONFIG) and pkg-config
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(TEMPOMESH_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/tempomesh)
install(EXPORT tempomeshTargets NAMESPACE tempomesh:: DESTINATION ${TEMPOMESH_CMAKE_DIR})
configure_package_config_file(cmake/tempomeshConfig.cmake.in ${PROJECT_BINARY_DIR}/tempomeshConfig.cmake
                              INSTALL_DESTINATION ${TEMPOMESH_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tempomeshConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tempomeshConfig.cmake ${PROJECT_BINARY_DIR}/tempomeshConfigVersion.cmake
        DESTINATION ${TEMPOMESH_CMAKE_DIR})
# pkg-config: the archives in link order (each before the stages it uses).
set(TEMPOMESH_PC_LIBS "")
set(pc_order ${TEMPOMESH_STAGE_TARGETS})
list(REVERSE pc_order)
foreach(target IN LISTS pc_order)
  string(APPEND TEMPOMESH_PC_LIBS " -l${target}")
endforeach()
if(TEMPOMESH_HAVE_MESHOPT)
  string(APPEND TEMPOMESH_PC_LIBS " -lmeshoptimizer")  # Debian's meshoptimizer has no .pc file
endif()
string(STRIP "${TEMPOMESH_PC_LIBS}" TEMPOMESH_PC_LIBS)
# The prefix relative to the .pc file, so that the package works wherever
# `cmake --install --prefix` puts it.
file(RELATIVE_PATH TEMPOMESH_PC_PREFIX "/root/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/root")
string(REGEX REPLACE "/$" "" TEMPOMESH_PC_PREFIX "${TEMPOMESH_PC_PREFIX}")
configure_file(cmake/tempomesh.pc.in ${PROJECT_BINARY_DIR}/tempomesh.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/tempomesh.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES LICENSE README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
