include(GoogleTest)

add_library(tempomesh_test_support INTERFACE)
target_include_directories(tempomesh_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(tempomesh_test_support INTERFACE
  TEMPOMESH_DATA_DIR="${TEMPOMESH_DATA_DIR}"
  TEMPOMESH_CLI="$<TARGET_FILE:tempomesh>")
target_link_libraries(tempomesh_test_support INTERFACE GTest::gtest_main tempomesh_options)

# One test executable per module, mirroring src/tempomesh/<stage>/.
function(tempomesh_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tempomesh_test_support ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

tempomesh_test(core_mesh_test core/mesh_test.cpp tempomesh::core)
tempomesh_test(core_topology_test core/topology_test.cpp tempomesh::core)
tempomesh_test(core_files_test core/files_test.cpp tempomesh::core)
tempomesh_test(core_sha256_test core/sha256_test.cpp tempomesh::core)
tempomesh_test(core_parallel_test core/parallel_test.cpp tempomesh::core)
tempomesh_test(core_seams_test core/seams_test.cpp tempomesh::core)
tempomesh_test(core_subdivide_test core/subdivide_test.cpp tempomesh::core)
tempomesh_test(core_facing_test core/facing_test.cpp tempomesh::core)
tempomesh_test(io_obj_test io/obj_test.cpp tempomesh::io)
tempomesh_test(io_ply_test io/ply_test.cpp tempomesh::io)
tempomesh_test(io_off_test io/off_test.cpp tempomesh::io)
tempomesh_test(io_draco_test io/draco_test.cpp tempomesh::io draco::draco)
tempomesh_test(io_gltf_test io/gltf_test.cpp tempomesh::io nlohmann_json::nlohmann_json)
tempomesh_test(io_sequence_test io/sequence_test.cpp tempomesh::io)
tempomesh_test(io_glb_export_test io/glb_export_test.cpp tempomesh::io nlohmann_json::nlohmann_json)
tempomesh_test(io_frame_writer_test io/frame_writer_test.cpp tempomesh::io nlohmann_json::nlohmann_json)
if(TEMPOMESH_HAVE_MESHOPT)  # decodes the compressed views to check them
  target_link_libraries(io_glb_export_test PRIVATE meshoptimizer::meshoptimizer)
  target_compile_definitions(io_glb_export_test PRIVATE TEMPOMESH_HAVE_MESHOPT)
endif()
# WebM files read back by libwebm's parser (Debian's libwebm-dev ships it alone).
tempomesh_test(io_webm_test io/webm_test.cpp tempomesh::io webm)
tempomesh_test(io_image_test io/image_test.cpp tempomesh::io stb)
target_include_directories(io_image_test PRIVATE ${STB_INCLUDE_DIR})
# ktx2png (tools/ktx2png, under Node) on one Liam KTX2 file; skips without Node, npm ci or the data.
tempomesh_test(tools_ktx2png_test tools/ktx2png_test.cpp tempomesh::io)
target_compile_definitions(tools_ktx2png_test PRIVATE TEMPOMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tempomesh_test(sample_test sample/sample_test.cpp tempomesh::sample tempomesh::io)
tempomesh_test(cli_test apps/cli_test.cpp tempomesh::io nlohmann_json::nlohmann_json)
add_dependencies(cli_test tempomesh)
target_compile_definitions(cli_test PRIVATE TEMPOMESH_TEST_STREAMS="${CMAKE_CURRENT_SOURCE_DIR}/codec/streams/v1.0"
                                             TEMPOMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tempomesh_test(shared_data_test data/shared_data_test.cpp tempomesh::io)
add_dependencies(shared_data_test tempomesh)
tempomesh_test(spatial_test spatial/spatial_test.cpp tempomesh::spatial)
tempomesh_test(eval_metrics_test eval/metrics_test.cpp tempomesh::eval)
tempomesh_test(eval_colour_test eval/colour_test.cpp tempomesh::eval)
tempomesh_test(eval_render_test eval/render_test.cpp tempomesh::eval)
tempomesh_test(eval_sequence_eval_test eval/sequence_eval_test.cpp tempomesh::eval tempomesh::io)
tempomesh_test(eval_plot_test eval/plot_test.cpp tempomesh::eval tempomesh::io stb)
target_include_directories(eval_plot_test PRIVATE ${STB_INCLUDE_DIR})
tempomesh_test(eval_cloudcompare_test eval/cloudcompare_test.cpp tempomesh::eval tempomesh::io)
tempomesh_test(remesh_test remesh/remesh_test.cpp tempomesh::remesh tempomesh::eval tempomesh::io)
tempomesh_test(remesh_halfedge_test remesh/halfedge_test.cpp tempomesh::remesh)
tempomesh_test(correspond_test correspond/correspond_test.cpp tempomesh::correspond)
tempomesh_test(landmarks_test correspond/landmarks_test.cpp tempomesh::correspond)
tempomesh_test(deform_test deform/deform_test.cpp tempomesh::deform tempomesh::io)
tempomesh_test(pose_fit_test deform/pose_fit_test.cpp tempomesh::deform)
tempomesh_test(track_test track/track_test.cpp tempomesh::track tempomesh::sample tempomesh::eval)
tempomesh_test(track_smooth_test track/smooth_test.cpp tempomesh::track)
tempomesh_test(track_key_rules_test track/key_rules_test.cpp tempomesh::track)
tempomesh_test(texture_bake_test texture/bake_test.cpp tempomesh::texture tempomesh::spatial)
tempomesh_test(video_test video/video_test.cpp tempomesh::video)
tempomesh_test(audio_test audio/audio_test.cpp tempomesh::audio)
tempomesh_test(serve_test serve/serve_test.cpp tempomesh::serve PkgConfig::CPPHTTPLIB)
tempomesh_test(package_reader_test package/package_reader_test.cpp tempomesh::package tempomesh::serve tempomesh::pipeline tempomesh::sample nlohmann_json::nlohmann_json fmt::fmt)
tempomesh_test(package_concat_test package/package_concat_test.cpp tempomesh::package tempomesh::pipeline tempomesh::sample nlohmann_json::nlohmann_json fmt::fmt)
set(test_streams "${CMAKE_CURRENT_SOURCE_DIR}/codec/streams")
tempomesh_test(codec_test codec/codec_test.cpp tempomesh::codec tempomesh::sample)
target_compile_definitions(codec_test PRIVATE TEMPOMESH_TEST_STREAMS="${test_streams}")
tempomesh_test(codec_concat_test codec/concat_test.cpp tempomesh::codec)
target_compile_definitions(codec_concat_test PRIVATE TEMPOMESH_TEST_STREAMS="${test_streams}")
tempomesh_test(codec_bitstream_test codec/bitstream_test.cpp tempomesh::codec tempomesh::sample)
target_compile_definitions(codec_bitstream_test PRIVATE TEMPOMESH_TEST_STREAMS="${test_streams}")
tempomesh_test(pipeline_test pipeline/pipeline_test.cpp tempomesh::pipeline tempomesh::sample tempomesh::spatial)
tempomesh_test(pipeline_driver_test pipeline/driver_test.cpp tempomesh::pipeline tempomesh::sample)
tempomesh_test(pipeline_source_test pipeline/source_test.cpp tempomesh::pipeline tempomesh::sample)
tempomesh_test(pipeline_sound_test pipeline/sound_test.cpp tempomesh::pipeline tempomesh::sample)
target_compile_definitions(pipeline_test PRIVATE TEMPOMESH_TEST_STREAMS="${test_streams}")
# Writes a new format version's folder of tests/codec/streams/ (golden and
# must-fail streams, decoded hashes); not a test.
add_executable(make_test_streams codec/make_test_streams.cpp)
target_link_libraries(make_test_streams PRIVATE tempomesh_test_support tempomesh::codec tempomesh::sample)
target_compile_definitions(make_test_streams PRIVATE TEMPOMESH_TEST_STREAMS="${test_streams}")
# Writes tests/hostile/files/'s crafted binary files (committed); not a test.
add_executable(make_hostile_files hostile/make_hostile_files.cpp)
target_link_libraries(make_hostile_files PRIVATE draco::draco)
tempomesh_test(hostile_test hostile/hostile_test.cpp tempomesh::core)
add_dependencies(hostile_test tempomesh)
target_compile_definitions(hostile_test PRIVATE TEMPOMESH_HOSTILE_FILES="${CMAKE_CURRENT_SOURCE_DIR}/hostile/files"
  TEMPOMESH_TEST_STREAMS="${CMAKE_CURRENT_SOURCE_DIR}/codec/streams/v1.0")

# The web player (web/, built by scripts/build_web.sh): the WebAssembly decoder
# against the native one under Node, and the player in headless Chromium. Both
# skip with a message (exit 77) when the player, Chromium or the npm packages are
# missing; not run in the sanitizer tree (the browser's work would dominate it).
if(NOT TEMPOMESH_SANITIZE)
  # A one-node Slurm on loopback (started and stopped by the script) runs scripts/slurm/ on the
  # sample capture; skips (exit 77) where slurm-wlm and munge are missing or cannot start.
  add_test(NAME Slurm.ArrayJobEncodesChunksAndJoinsThem
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.sh $<TARGET_FILE:tempomesh> ${PROJECT_SOURCE_DIR})
  set_tests_properties(Slurm.ArrayJobEncodesChunksAndJoinsThem PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 COST 30)
  add_executable(grid_dump web/grid_dump.cpp)
  target_link_libraries(grid_dump PRIVATE tempomesh::codec)
  find_program(TEMPOMESH_NODE node)
  if(TEMPOMESH_NODE)
    add_test(NAME WebDecoder.MatchesTheNativeDecoderBitForBit
             COMMAND ${TEMPOMESH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/wasm_decoder_test.mjs
                     $<TARGET_FILE:tempomesh> $<TARGET_FILE:grid_dump>)
    add_test(NAME WebPlayer.PlaysSeeksAndSwitchesInHeadlessChromium
             COMMAND ${TEMPOMESH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/player_test.mjs $<TARGET_FILE:tempomesh>)
    # The sound in step with the picture: the sample's clicks heard on their frames.
    add_test(NAME WebPlayer.SoundLeadsAndPictureFollowsInHeadlessChromium
             COMMAND ${TEMPOMESH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/sound_sync_test.mjs $<TARGET_FILE:tempomesh>)
    # The three.js module in hosts of its own (examples/web/): two packages in one scene, leaks,
    # four at once, the first frame, the performer's front, the WebXR page.
    add_test(NAME WebVolume.TwoPackagesInAHostsSceneInHeadlessChromium
             COMMAND ${TEMPOMESH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/volume_test.mjs $<TARGET_FILE:tempomesh>)
    add_test(NAME WebVolume.TypeDeclarationsCompileWithATypeScriptHost
             COMMAND ${TEMPOMESH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/types_test.mjs)
    # Exported glTF read by three.js's GLTFLoader and stepped frame by frame.
    add_test(NAME WebGlb.PlaysEveryFrameInThreeJsInHeadlessChromium
             COMMAND ${TEMPOMESH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/glb_test.mjs $<TARGET_FILE:tempomesh>)
    set_tests_properties(WebDecoder.MatchesTheNativeDecoderBitForBit WebPlayer.PlaysSeeksAndSwitchesInHeadlessChromium
                         WebPlayer.SoundLeadsAndPictureFollowsInHeadlessChromium
                         WebVolume.TwoPackagesInAHostsSceneInHeadlessChromium
                         WebVolume.TypeDeclarationsCompileWithATypeScriptHost
                         WebGlb.PlaysEveryFrameInThreeJsInHeadlessChromium
                         PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
    # The browsers one at a time (two software renderers on two cores would miss the frames
    # the timing checks look for), and the longest first (a fresh clone has no timings for
    # ctest to order by): their minutes overlap the many short tests instead of following them.
    set_tests_properties(WebPlayer.PlaysSeeksAndSwitchesInHeadlessChromium
                         WebPlayer.SoundLeadsAndPictureFollowsInHeadlessChromium
                         WebVolume.TwoPackagesInAHostsSceneInHeadlessChromium
                         WebGlb.PlaysEveryFrameInThreeJsInHeadlessChromium PROPERTIES RESOURCE_LOCK chromium)
    set_tests_properties(WebVolume.TwoPackagesInAHostsSceneInHeadlessChromium PROPERTIES COST 120)
    set_tests_properties(WebPlayer.SoundLeadsAndPictureFollowsInHeadlessChromium
                         WebPlayer.PlaysSeeksAndSwitchesInHeadlessChromium PROPERTIES COST 70)
  endif()
endif()
