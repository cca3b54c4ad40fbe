// libFuzzer target for the texture track's video decoding (scripts/fuzz.sh):
// the first byte picks what the rest is:
//   0: a .tmv stream: each segment's texture block (codec/stream_reader.cpp)
//      decoded by VideoGroupDecoder (dav1d or libvpx);
//   1: one group without the container: u8 codec, u16 width, u16 height, then
//      packets, each a u32 size and its bytes.
// Pictures are limited to 256 x 256 texels so that runs stay fast.
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/video/video.h"

#include <cstddef>
#include <cstdint>
#include <vector>

using namespace tempomesh;

namespace {

constexpr int kMaxSide = 256;

void decode_group(std::uint32_t codec_id, int width, int height,
                  const std::vector<std::vector<std::uint8_t>>& packets) {
  const auto codec = video_codec_from_id(codec_id);
  if (!codec || width > kMaxSide || height > kMaxSide) return;
  VideoGroupDecoder decoder(*codec, width, height, 1);
  for (const auto& p : packets) {
    const Image picture = decoder.decode(p.data(), p.size());
    if (picture.width != width || picture.height != height) __builtin_trap();
  }
}

std::uint32_t le(const std::uint8_t* p, int n) {
  std::uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const unsigned mode = data[0] % 2;
  ++data;
  --size;
  try {
    if (mode == 0) {
      const StreamReader r = StreamReader::from_memory(std::vector<std::uint8_t>(data, data + size), "fuzz");
      if (!r.info().has_texture()) return 0;
      for (std::size_t i = 0; i < r.segments().size(); ++i) {
        try {
          const SegmentTexture t = r.segment_texture(i);
          decode_group(t.codec, t.width, t.height, t.packets);
        } catch (const DecodeError&) {
        }
      }
    } else {
      if (size < 5) return 0;
      const std::uint32_t codec = data[0];
      const int width = static_cast<int>(le(data + 1, 2)), height = static_cast<int>(le(data + 3, 2));
      std::vector<std::vector<std::uint8_t>> packets;
      std::size_t at = 5;
      while (at + 4 <= size && packets.size() < 64) {
        const std::uint32_t n = le(data + at, 4);
        at += 4;
        if (n > size - at) break;
        packets.emplace_back(data + at, data + at + n);
        at += n;
      }
      decode_group(codec, width, height, packets);
    }
  } catch (const Error&) {
    // Damage reported: what the decoder must do.
  }
  return 0;
}
