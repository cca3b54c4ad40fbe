# The stream decoder's sources, relative to src/tempomesh: the codec's decoder
# (standard C++ on integers) and the parts of the core it uses. The native
# library (src/tempomesh/CMakeLists.txt) and the browser's WebAssembly module
# (web/wasm/CMakeLists.txt) compile this one list: no fork of the decoder.
set(tempomesh_codec_decoder_sources codec/key_coder.cpp codec/detail/inter_state.cpp codec/inter_decoder.cpp
    codec/detail/container.cpp codec/stream_reader.cpp)
set(tempomesh_core_decoder_sources core/mesh.cpp core/files.cpp core/seams.cpp)
