// libFuzzer target for the .tmv decoder (scripts/fuzz.sh builds and runs it).
// The first byte picks what the rest is fed to:
//   0: a whole stream (header, index or scan, segments with their checksums,
//      texture and sound blocks);
//   1: a key block (past the checksum: the coder itself);
//   2: inter frame blocks for a fixed key frame (split at every 0xFF 0x00 pair).
#include "tempomesh/codec/inter_coder.h"
#include "tempomesh/codec/key_coder.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"

#include <cstddef>
#include <cstdint>
#include <vector>

using namespace tempomesh;

namespace {

const codec::QuantizedKey& fixed_key() {
  static const codec::QuantizedKey key = [] {
    Mesh m;  // a 4 x 4 grid with UVs
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        m.positions.emplace_back(i, j, (i * j) % 3);
        m.uvs.emplace_back(i / 3.0, j / 3.0);
      }
    for (std::uint32_t j = 0; j < 3; ++j)
      for (std::uint32_t i = 0; i < 3; ++i) {
        const std::uint32_t a = j * 4 + i;
        m.faces.push_back({a, a + 1, a + 5});
        m.faces.push_back({a, a + 5, a + 4});
      }
    m.uv_faces = m.faces;
    codec::Grid3 grid;
    grid.step = 0.01;
    codec::KeyParameters c;
    c.quant = 16;
    c.residual_step = 8;
    c.lattice_shift = 6;
    return codec::encode_key(m, grid, c).decoded;
  }();
  return key;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const unsigned mode = data[0] % 3;
  ++data;
  --size;
  try {
    if (mode == 0) {
      const StreamReader r = StreamReader::from_memory(std::vector<std::uint8_t>(data, data + size), "fuzz");
      DecodeOptions o;
      o.skip_damaged = true;
      r.decode([](std::size_t, const Mesh&) {}, o, [](const SegmentInfo&, const DecodeError&) {});
      for (std::size_t i = 0; i < r.segments().size(); ++i) {
        try {
          (void)r.key_texture(i);  // the key's texture reference alone, as info and decode read it
        } catch (const DecodeError&) {
        }
        if (r.info().has_sound()) {
          try {  // the sound blocks (their packets go to the Opus decoder: tests/audio/fuzz_sound.cpp)
            (void)r.segment_sound(i);
          } catch (const DecodeError&) {
          }
        }
        if (!r.info().has_texture()) continue;
        try {  // the texture blocks (their packets go to a video decoder)
          (void)r.segment_texture(i);
        } catch (const DecodeError&) {
        }
      }
    } else if (mode == 1) {
      try {
        (void)codec::key_texture_reference(data, size, "fuzz key");
      } catch (const DecodeError&) {
      }
      const codec::QuantizedKey k = codec::decode_key(data, size, "fuzz key");
      codec::InterDecoder inter(k);
    } else {
      codec::InterDecoder inter(fixed_key());
      std::size_t start = 0;
      for (std::size_t i = 0; i + 1 <= size; ++i) {
        if (i + 1 == size || (data[i] == 0xFF && data[i + 1] == 0x00)) {
          const std::size_t end = i + 1 == size ? size : i;
          inter.decode(data + start, end - start, "fuzz frame");
          start = i + 2;
          ++i;
        }
      }
    }
  } catch (const Error&) {
    // Damage reported: what the decoder must do.
  }
  return 0;
}
