// Writes what the native decoder decodes from a stream, for the WebAssembly
// decoder's test (tests/web/wasm_decoder_test.mjs) to compare bit for bit:
// per segment and frame, every vertex's grid position (3 x int32, little
// endian). Not a test itself.
//   grid_dump STREAM.tmv OUT.bin
#include "tempomesh/codec/stream.h"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: grid_dump STREAM.tmv OUT.bin\n");
    return 2;
  }
  try {
    const tempomesh::StreamReader reader = tempomesh::StreamReader::open(argv[1]);
    std::vector<std::int32_t> out;
    for (std::size_t s = 0; s < reader.segments().size(); ++s)
      reader.decode_segment_grid(s, [&](std::size_t, const tempomesh::codec::QuantizedKey&,
                                        const std::vector<tempomesh::codec::IVec3>& q) {
        for (const auto& p : q) out.insert(out.end(), p.begin(), p.end());
      });
    std::ofstream f(argv[2], std::ios::binary);
    f.write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size() * 4));
    if (!f) throw tempomesh::IoError(std::string(argv[2]) + ": cannot write");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
