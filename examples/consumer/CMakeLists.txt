# A project that uses an installed tempomesh through its CMake package:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/where/tempomesh/is/installed
#   cmake --build build-consumer && build-consumer/remesh_and_stream in.obj out.tmv
# scripts/test.sh builds and runs it against `cmake --install build --prefix build/install`.
cmake_minimum_required(VERSION 3.25)
project(tempomesh_consumer LANGUAGES CXX)

# Either the installed package, or (-DTEMPOMESH_SOURCE_DIR=...) the source tree
# as a subproject, which builds the libraries only (no tests, benchmarks or CLI).
set(TEMPOMESH_SOURCE_DIR "" CACHE PATH "Use this tempomesh source tree as a subproject instead of find_package")
if(TEMPOMESH_SOURCE_DIR)
  add_subdirectory(${TEMPOMESH_SOURCE_DIR} tempomesh)
else()
  find_package(tempomesh 0.1 CONFIG REQUIRED)
endif()

add_executable(remesh_and_stream main.cpp)
target_compile_features(remesh_and_stream PRIVATE cxx_std_20)
target_link_libraries(remesh_and_stream PRIVATE tempomesh::io tempomesh::remesh tempomesh::codec tempomesh::eval)
