# The command line: one file per verb, each a thin layer over one library call.
add_executable(tempomesh main.cpp cmd_eval.cpp cmd_info.cpp cmd_remesh.cpp cmd_sample.cpp cmd_track.cpp
                         cmd_encode.cpp cmd_decode.cpp cmd_package.cpp cmd_serve.cpp shared.cpp)
target_link_libraries(tempomesh PRIVATE tempomesh::core tempomesh::io tempomesh::sample tempomesh::eval
                      tempomesh::remesh tempomesh::track tempomesh::codec tempomesh::pipeline tempomesh::texture tempomesh::video
                      tempomesh::serve tempomesh::stream
                      tempomesh_options CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
install(TARGETS tempomesh EXPORT tempomeshTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
