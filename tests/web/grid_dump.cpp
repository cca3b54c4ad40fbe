// Writes what the native decoder decodes from a stream, for the WebAssembly
// decoder's test (tests/web/wasm_decoder_test.mjs) to compare bit for bit:
// per segment and frame, every vertex's grid position (3 x int32, little
// endian); with a texture track, each segment's texture block as OUT.bin.N.tmt (a package's
// texture file) and, in OUT.bin.json, the layout the native reader finds in each (codec id
// and name, picture size, each packet's offset and size); with a sound track, each segment's
// sound block as OUT.bin.N.tma and its layout in OUT.bin.sound.json. Not a test itself.
//   grid_dump STREAM.tmv OUT.bin
#include "tempomesh/codec/stream.h"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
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
    std::string json = "[";
    for (std::size_t s = 0; reader.info().has_texture() && s < reader.segments().size(); ++s) {
      const std::vector<std::uint8_t> block = reader.segment_files(s, {}, {}).texture;
      std::ofstream(std::string(argv[2]) + "." + std::to_string(s) + ".tmt", std::ios::binary)
          .write(reinterpret_cast<const char*>(block.data()), static_cast<std::streamsize>(block.size()));
      const tempomesh::TextureBlockLayout t = tempomesh::texture_block_layout(
          block.data(), block.size(), 0, reader.segments()[s].frames, "block");
      json += (s ? "," : "") + std::string("{\"codec\":") + std::to_string(t.codec) + ",\"name\":\"" +
              std::string(tempomesh::texture_codec_name(t.codec)) +
              "\",\"width\":" + std::to_string(t.width) + ",\"height\":" + std::to_string(t.height) +
              ",\"frames\":" + std::to_string(reader.segments()[s].frames) + ",\"packets\":[";
      for (std::size_t k = 0; k < t.packets.size(); ++k)
        json += (k ? "," : "") + std::string("[") + std::to_string(t.packets[k].first) + "," +
                std::to_string(t.packets[k].second) + "]";
      json += "]}";
    }
    std::ofstream(std::string(argv[2]) + ".json") << json << "]\n";
    // With a sound track, each segment's sound block as OUT.bin.N.tma (a package's sound file)
    // and, in OUT.bin.sound.json, the layout the native reader finds in it.
    std::string sound = "[";
    for (std::size_t s = 0; reader.info().has_sound() && s < reader.segments().size(); ++s) {
      const std::vector<std::uint8_t> block = reader.sound_block(s);
      std::ofstream(std::string(argv[2]) + "." + std::to_string(s) + ".tma", std::ios::binary)
          .write(reinterpret_cast<const char*>(block.data()), static_cast<std::streamsize>(block.size()));
      const tempomesh::SoundBlockLayout b =
          tempomesh::sound_block_layout(block.data(), block.size(), "block");
      sound +=
          (s ? "," : "") + std::string("{\"codec\":") + std::to_string(b.sound.codec) +
          ",\"channels\":" + std::to_string(b.sound.channels) + ",\"rate\":" + std::to_string(b.sound.rate) +
          ",\"firstSample\":" + std::to_string(b.sound.first_sample) +
          ",\"samples\":" + std::to_string(b.sound.samples) + ",\"skip\":" + std::to_string(b.sound.skip) +
          ",\"firstFrame\":" + std::to_string(b.header.first_frame) +
          ",\"frames\":" + std::to_string(b.header.frames) + ",\"packets\":[";
      for (std::size_t k = 0; k < b.packets.size(); ++k)
        sound += (k ? "," : "") + std::string("[") + std::to_string(b.packets[k].first) + "," +
                 std::to_string(b.packets[k].second) + "]";
      sound += "]}";
    }
    std::ofstream(std::string(argv[2]) + ".sound.json") << sound << "]\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
