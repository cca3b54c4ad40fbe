# Benchmarks on the real data in TEMPOMESH_DATA_DIR (see docs/BENCHMARKS.md).
add_executable(io_bench io_bench.cpp)
target_link_libraries(io_bench PRIVATE tempomesh::io benchmark::benchmark tinyobjloader::tinyobjloader tempomesh_options)
target_include_directories(io_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(io_bench PRIVATE TEMPOMESH_DATA_DIR="${TEMPOMESH_DATA_DIR}")

add_executable(closest_bench closest_bench.cpp)
target_link_libraries(closest_bench PRIVATE tempomesh::spatial tempomesh::io benchmark::benchmark tempomesh_options)
target_include_directories(closest_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(closest_bench PRIVATE TEMPOMESH_DATA_DIR="${TEMPOMESH_DATA_DIR}")

add_executable(eval_bench eval_bench.cpp)
target_link_libraries(eval_bench PRIVATE tempomesh::eval tempomesh::io benchmark::benchmark tempomesh_options)
target_include_directories(eval_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(eval_bench PRIVATE TEMPOMESH_DATA_DIR="${TEMPOMESH_DATA_DIR}")

# Optional: CGAL (GPL) is used by this comparison only, never by the product.
option(TEMPOMESH_BENCH_CGAL "Build bench/remesh_vs_cgal against CGAL (GPL, libcgal-dev)" OFF)
if(TEMPOMESH_BENCH_CGAL)
  find_package(CGAL REQUIRED)
  add_executable(remesh_vs_cgal remesh_vs_cgal.cpp)
  target_link_libraries(remesh_vs_cgal PRIVATE tempomesh::remesh tempomesh::eval tempomesh::io CGAL::CGAL)
endif()

add_executable(track_ground_truth track_ground_truth.cpp)
target_link_libraries(track_ground_truth PRIVATE tempomesh::track tempomesh::sample tempomesh::eval tempomesh::io tempomesh_options)

add_executable(pose_fit pose_fit.cpp)
target_link_libraries(pose_fit PRIVATE tempomesh::deform tempomesh::eval tempomesh::io tempomesh_options)

add_executable(codec_vs_draco codec_vs_draco.cpp)
target_link_libraries(codec_vs_draco PRIVATE tempomesh::pipeline tempomesh::codec tempomesh::track tempomesh::eval tempomesh::io draco::draco
                      fmt::fmt nlohmann_json::nlohmann_json tempomesh_options)

add_executable(parallel_bench parallel_bench.cpp)
target_link_libraries(parallel_bench PRIVATE tempomesh::core benchmark::benchmark tempomesh_options)

add_executable(texture_video texture_video.cpp)
target_link_libraries(texture_video PRIVATE tempomesh::video tempomesh::io fmt::fmt tempomesh_options)
# Optional: x264 (GPL, libx264-dev) in this comparison only, never in the product.
option(TEMPOMESH_BENCH_X264 "Build bench/texture_video with H.264 by x264 (GPL, libx264-dev)" OFF)
if(TEMPOMESH_BENCH_X264)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(X264 REQUIRED IMPORTED_TARGET x264)
  target_link_libraries(texture_video PRIVATE PkgConfig::X264)
  target_compile_definitions(texture_video PRIVATE TEMPOMESH_BENCH_X264)
endif()

add_executable(bake bake.cpp)
target_link_libraries(bake PRIVATE tempomesh::texture tempomesh::io fmt::fmt tempomesh_options)
# The web player's decoding path built natively, against its WebAssembly build (bench/wasm_vs_native.sh).
add_executable(decode_speed decode_speed.cpp ${PROJECT_SOURCE_DIR}/web/wasm/decoder.cpp)
target_link_libraries(decode_speed PRIVATE tempomesh::codec tempomesh_options)
# How far an exported .glb's frames are from the stream's (bench/glb_vs_gltfpack.sh).
add_executable(glb_error glb_error.cpp)
target_link_libraries(glb_error PRIVATE tempomesh::io tempomesh::codec tempomesh::spatial fmt::fmt tempomesh_options)

# The sound track kept: a decoded sound against its input (lag, level, SNR), and decodes
# starting at each group against the whole (docs/BENCHMARKS.md, "Sound").
add_executable(sound_sync sound_sync.cpp)
target_link_libraries(sound_sync PRIVATE tempomesh::pipeline tempomesh::audio nlohmann_json::nlohmann_json tempomesh_options)
