# The command line: one file per verb, each a thin layer over one library call.
add_executable(tempomesh main.cpp cmd_eval.cpp cmd_info.cpp cmd_remesh.cpp cmd_sample.cpp cmd_track.cpp
                         cmd_encode.cpp cmd_concat.cpp cmd_decode.cpp cmd_export.cpp cmd_package.cpp cmd_serve.cpp shared.cpp)
target_link_libraries(tempomesh PRIVATE tempomesh::core tempomesh::io tempomesh::sample tempomesh::eval
                      tempomesh::remesh tempomesh::track tempomesh::codec tempomesh::pipeline tempomesh::texture tempomesh::video
                      tempomesh::serve tempomesh::package
                      tempomesh_options CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
install(TARGETS tempomesh EXPORT tempomeshTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The web player (web/index.html and web/dist, made by scripts/build_web.sh) that
# `tempomesh serve` serves behind a package: the source tree's for a build tree,
# share/tempomesh/web once installed.
target_compile_definitions(tempomesh PRIVATE TEMPOMESH_SOURCE_WEB_DIR="${PROJECT_SOURCE_DIR}/web"
                           TEMPOMESH_INSTALLED_WEB_DIR="${CMAKE_INSTALL_DATADIR}/tempomesh/web")
install(FILES ${PROJECT_SOURCE_DIR}/web/index.html ${PROJECT_SOURCE_DIR}/web/package.json
        DESTINATION ${CMAKE_INSTALL_DATADIR}/tempomesh/web)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/dist DESTINATION ${CMAKE_INSTALL_DATADIR}/tempomesh/web OPTIONAL
        PATTERN "*.map" EXCLUDE)
