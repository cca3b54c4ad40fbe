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
tempomesh_test(io_obj_test io/obj_test.cpp tempomesh::io)
tempomesh_test(io_ply_test io/ply_test.cpp tempomesh::io)
tempomesh_test(io_off_test io/off_test.cpp tempomesh::io)
tempomesh_test(io_draco_test io/draco_test.cpp tempomesh::io draco::draco)
tempomesh_test(io_gltf_test io/gltf_test.cpp tempomesh::io nlohmann_json::nlohmann_json)
tempomesh_test(io_sequence_test io/sequence_test.cpp tempomesh::io)
tempomesh_test(sample_test sample/sample_test.cpp tempomesh::sample tempomesh::io)
tempomesh_test(cli_test apps/cli_test.cpp tempomesh::io nlohmann_json::nlohmann_json)
add_dependencies(cli_test tempomesh)
tempomesh_test(shared_data_test data/shared_data_test.cpp tempomesh::io)
add_dependencies(shared_data_test tempomesh)
tempomesh_test(eval_bvh_test eval/bvh_test.cpp tempomesh::eval)
tempomesh_test(eval_metrics_test eval/metrics_test.cpp tempomesh::eval)
tempomesh_test(eval_plot_test eval/plot_test.cpp tempomesh::eval tempomesh::io stb)
target_include_directories(eval_plot_test PRIVATE ${STB_INCLUDE_DIR})
tempomesh_test(eval_cloudcompare_test eval/cloudcompare_test.cpp tempomesh::eval tempomesh::io)
