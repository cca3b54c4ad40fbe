# One static library per pipeline stage, each with a tempomesh:: alias, all
# installed and exported (tempomeshTargets); see docs/ARCHITECTURE.md for the
# layers, which scripts/check_layers.sh checks.
include(GNUInstallDirs)

# The version header, from project() (the one place the version is set).
set(TEMPOMESH_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
configure_file(core/version.h.in ${TEMPOMESH_GENERATED_INCLUDE_DIR}/tempomesh/core/version.h @ONLY)

function(tempomesh_stage name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(tempomesh_${name} STATIC ${ARG_SOURCES})
  add_library(tempomesh::${name} ALIAS tempomesh_${name})
  set_target_properties(tempomesh_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_compile_features(tempomesh_${name} PUBLIC cxx_std_20)
  target_include_directories(tempomesh_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                             $<BUILD_INTERFACE:${TEMPOMESH_GENERATED_INCLUDE_DIR}>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(tempomesh_${name} PUBLIC ${ARG_PUBLIC} PRIVATE $<BUILD_INTERFACE:tempomesh_options> ${ARG_PRIVATE})
  set_property(GLOBAL APPEND PROPERTY TEMPOMESH_STAGES ${name})
endfunction()

tempomesh_stage(core
  SOURCES core/mesh.cpp core/geometry.cpp core/topology.cpp core/progress.cpp core/log.cpp core/files.cpp core/parallel.cpp
          core/image.cpp core/sha256.cpp core/seams.cpp core/subdivide.cpp core/facing.cpp
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE fmt::fmt)

tempomesh_stage(io
  SOURCES io/io.cpp io/obj.cpp io/ply.cpp io/off.cpp io/draco.cpp io/gltf.cpp io/glb_export.cpp io/sequence.cpp io/frame_files.cpp
          io/summary.cpp io/image.cpp io/frame_writer.cpp io/glb_writer.cpp io/webm.cpp io/detail/tiny_gltf_impl.cpp
  PUBLIC tempomesh::core
  PRIVATE fmt::fmt draco::draco nlohmann_json::nlohmann_json)
# tinygltf is compiled here from Debian's header (its shared library's ABI does
# not match a C++20 build); images are never decoded, so stb is left out.
target_compile_definitions(tempomesh_io PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE)
set_source_files_properties(io/detail/tiny_gltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")
# Texture images: PNG through libpng, JPEG through libjpeg-turbo (io/image.cpp).
target_link_libraries(tempomesh_io PRIVATE PNG::PNG PkgConfig::TURBOJPEG)
# glTF export's EXT_meshopt_compression (io/glb_export.cpp), when Debian's
# libmeshoptimizer-dev is there (cmake/dependencies.cmake); without it the
# export writes uncompressed files and says so when asked to compress.
if(TEMPOMESH_HAVE_MESHOPT)
  target_link_libraries(tempomesh_io PRIVATE meshoptimizer::meshoptimizer)
  target_compile_definitions(tempomesh_io PRIVATE TEMPOMESH_HAVE_MESHOPT)
endif()

tempomesh_stage(sample
  SOURCES sample/sample.cpp
  PUBLIC tempomesh::core tempomesh::audio
  PRIVATE tempomesh::io tempomesh::remesh tempomesh::spatial fmt::fmt nlohmann_json::nlohmann_json Threads::Threads stb)
target_include_directories(tempomesh_sample PRIVATE ${STB_INCLUDE_DIR})

# Spatial queries every geometric stage shares: closest points on triangles
# (TriangleBvh), nearest points (PointTree), surface sampling, C2M distances.
tempomesh_stage(spatial
  SOURCES spatial/bvh.cpp spatial/sampling.cpp spatial/point_tree.cpp spatial/distance.cpp
    spatial/walk.cpp
  PUBLIC tempomesh::core
  PRIVATE fmt::fmt Threads::Threads)
target_include_directories(tempomesh_spatial PRIVATE ${NANOFLANN_INCLUDE_DIR})

tempomesh_stage(eval
  SOURCES eval/metrics.cpp eval/sequence_eval.cpp eval/error_map.cpp eval/plot.cpp eval/colour.cpp eval/render.cpp
          eval/detail/easy_font.cpp
  PUBLIC tempomesh::core tempomesh::spatial tempomesh::io
  PRIVATE fmt::fmt Threads::Threads stb)
target_include_directories(tempomesh_eval PRIVATE ${STB_INCLUDE_DIR})
set_source_files_properties(eval/detail/easy_font.cpp PROPERTIES COMPILE_OPTIONS "-w")

tempomesh_stage(remesh
  SOURCES remesh/halfedge.cpp remesh/remesh.cpp remesh/uv_transfer.cpp
  PUBLIC tempomesh::core
  PRIVATE tempomesh::spatial fmt::fmt Threads::Threads)

tempomesh_stage(correspond
  SOURCES correspond/correspond.cpp correspond/landmarks.cpp
  PUBLIC tempomesh::core tempomesh::spatial
  PRIVATE Threads::Threads)

tempomesh_stage(deform
  SOURCES deform/deform.cpp deform/graph.cpp deform/gauss_newton.cpp deform/fine_fit.cpp deform/pose_fit.cpp
  PUBLIC tempomesh::core tempomesh::correspond tempomesh::spatial
  PRIVATE Threads::Threads)

tempomesh_stage(track
  SOURCES track/track.cpp track/key_rules.cpp track/smooth.cpp
  PUBLIC tempomesh::core tempomesh::correspond tempomesh::deform tempomesh::remesh tempomesh::spatial
  PRIVATE fmt::fmt)

# The bitstream, on the core alone. The decoder's sources (the key coder, the
# inter decoder and its state, the container and the reader) are standard C++
# on integers, meant to be compiled as they are for the browser; the encoder
# adds the lattice fit (Eigen's sparse Cholesky) and the writer.
include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/decoder_sources.cmake)
set(codec_decoder_sources ${tempomesh_codec_decoder_sources})
tempomesh_stage(codec
  SOURCES ${codec_decoder_sources} codec/inter_encoder.cpp codec/detail/lattice_fit.cpp codec/stream_writer.cpp
          codec/concat.cpp
  PUBLIC tempomesh::core)

# Texture: each frame's own texture re-baked onto the key frame's atlas.
tempomesh_stage(texture
  SOURCES texture/bake.cpp
  PUBLIC tempomesh::core
  PRIVATE tempomesh::spatial fmt::fmt Threads::Threads)

# The texture track's video coding: AV1 (libaom, dav1d) and VP9 (libvpx),
# BSD-licensed libraries used directly (not through GPL-tainted libavcodec).
tempomesh_stage(video
  SOURCES video/video.cpp
  PUBLIC tempomesh::core
  PRIVATE fmt::fmt PkgConfig::AOM PkgConfig::DAV1D PkgConfig::VPX)

# The sound track: sound files (libsndfile), resampling (soxr), Opus (libopus).
tempomesh_stage(audio
  SOURCES audio/sound.cpp audio/opus.cpp
  PUBLIC tempomesh::core tempomesh::codec
  PRIVATE PkgConfig::SNDFILE PkgConfig::SOXR PkgConfig::OPUS)

# The stages put together: read -> track -> smooth -> code -> bake -> video.
# Serving packaged streams over HTTP (cpp-httplib, Debian's libcpp-httplib-dev).
tempomesh_stage(serve
  SOURCES serve/serve.cpp
  PUBLIC tempomesh::core
  PRIVATE fmt::fmt PkgConfig::CPPHTTPLIB Threads::Threads)

# Packaged streams' manifests, reading packages from a folder or over HTTP (cpp-httplib's
# client), joining packages of chunks.
tempomesh_stage(package
  SOURCES package/manifest.cpp package/package_reader.cpp package/package_concat.cpp package/package_writer.cpp
  PUBLIC tempomesh::core tempomesh::codec
  PRIVATE tempomesh::video fmt::fmt nlohmann_json::nlohmann_json PkgConfig::CPPHTTPLIB)

tempomesh_stage(pipeline
  SOURCES pipeline/options.cpp pipeline/driver.cpp pipeline/group_writer.cpp pipeline/encode.cpp pipeline/rendition.cpp
          pipeline/package.cpp pipeline/track_files.cpp pipeline/chunks.cpp pipeline/source.cpp pipeline/evaluate.cpp
          pipeline/report.cpp pipeline/webm_export.cpp
  PUBLIC tempomesh::codec tempomesh::track tempomesh::io tempomesh::texture tempomesh::video tempomesh::audio
         tempomesh::remesh tempomesh::package tempomesh::eval
  PRIVATE tempomesh::spatial fmt::fmt nlohmann_json::nlohmann_json)

# --- install: libraries, public headers (not detail/), CMake package, pkg-config
get_property(stages GLOBAL PROPERTY TEMPOMESH_STAGES)
set(stage_targets "")
foreach(stage IN LISTS stages)
  list(APPEND stage_targets tempomesh_${stage})
endforeach()
install(TARGETS ${stage_targets} EXPORT tempomeshTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/tempomesh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h" PATTERN "detail" EXCLUDE)
install(FILES ${TEMPOMESH_GENERATED_INCLUDE_DIR}/tempomesh/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tempomesh/core)
set(TEMPOMESH_STAGE_TARGETS ${stage_targets} PARENT_SCOPE)
