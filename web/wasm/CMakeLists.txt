# The stream decoder as a WebAssembly module for the web player (emscripten):
#   emcmake cmake -S web/wasm -B build-wasm -G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build build-wasm
# writes build-wasm/tempomesh_decoder.{mjs,wasm}: an ES module factory that runs in
# a page, a Web Worker and Node. The sources are the native decoder's own
# (cmake/decoder_sources.cmake).
cmake_minimum_required(VERSION 3.20)
project(tempomesh_wasm CXX)
if(NOT EMSCRIPTEN)
  message(FATAL_ERROR "web/wasm is built with emscripten: emcmake cmake -S web/wasm -B build-wasm")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(root ${CMAKE_CURRENT_LIST_DIR}/../..)
include(${root}/cmake/decoder_sources.cmake)
set(sources)
foreach(s IN LISTS tempomesh_codec_decoder_sources tempomesh_core_decoder_sources)
  list(APPEND sources ${root}/src/tempomesh/${s})
endforeach()
add_executable(tempomesh_decoder decoder.cpp ${sources})
set_target_properties(tempomesh_decoder PROPERTIES SUFFIX ".mjs")
# Debian's Eigen and fmt headers (both header-only here), without the rest of /usr/include
# (the host's C library must not shadow emscripten's).
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/include)
file(CREATE_LINK /usr/include/fmt ${CMAKE_BINARY_DIR}/include/fmt SYMBOLIC)
target_include_directories(tempomesh_decoder PRIVATE ${root}/src /usr/include/eigen3 ${CMAKE_BINARY_DIR}/include)
# Eigen's own vectorization is not needed by the decoder (integers); no asserts.
target_compile_definitions(tempomesh_decoder PRIVATE EIGEN_DONT_VECTORIZE NDEBUG FMT_HEADER_ONLY)
# WebAssembly's own exceptions: the decoder throws DecodeError on damage, and
# emscripten's JavaScript exceptions would wrap every call that may throw.
target_compile_options(tempomesh_decoder PRIVATE -O3 -fwasm-exceptions -Wall -Wextra)
target_link_options(tempomesh_decoder PRIVATE
  -O3 -fwasm-exceptions
  -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createTempomeshDecoder
  -sENVIRONMENT=web,worker,node
  -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=2GB
  -sFILESYSTEM=0
  "-sEXPORTED_FUNCTIONS=['_malloc','_free','_tm_error','_tm_open','_tm_close','_tm_info','_tm_segment_info','_tm_decode_segment','_tm_counts','_tm_texture_block','_tm_sound_block','_tm_texture_codec_name','_tm_grid','_tm_positions','_tm_uvs','_tm_indices']"
  "-sEXPORTED_RUNTIME_METHODS=['UTF8ToString','HEAPU8','HEAP32','HEAPU32','HEAPF32','HEAPF64']")
