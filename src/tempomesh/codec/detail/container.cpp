#include "tempomesh/codec/detail/container.h"

#include "tempomesh/codec/detail/bytes.h"

#include <algorithm>
#include <cstring>

namespace tempomesh::codec {

std::vector<std::uint8_t> header_bytes(const StreamInfo& info, std::uint64_t index_offset,
                                       std::uint32_t index_size) {
  ByteWriter w;
  w.bytes(kMagic.data(), kMagic.size());
  w.u16(kTmvVersionMajor);
  w.u16(info.chunk ? 2 : info.has_texture() ? 1 : 0);  // the oldest minor version with what it uses
  w.u32((info.has_uvs ? kFlagUvs : 0) | (info.has_texture() ? kFlagTexture : 0));
  w.u32(info.frames);
  w.u32(info.segments);
  w.f64(info.fps);
  w.f64(info.tolerance);
  for (int a = 0; a < 3; ++a) w.f64(info.bbox_min[a]);
  for (int a = 0; a < 3; ++a) w.f64(info.bbox_max[a]);
  w.u64(index_offset);
  w.u32(index_size);
  std::array<std::uint8_t, 8> units{};
  std::memcpy(units.data(), info.units.data(), std::min<std::size_t>(8, info.units.size()));
  w.bytes(units.data(), units.size());
  w.u32(crc32(w.data().data(), w.size()));
  return w.take();
}

std::vector<std::uint8_t> chunk_record_bytes(const ChunkInfo& chunk) {
  ByteWriter w;
  w.u32(kChunkMagic);
  w.u32(chunk.first);
  w.u32(chunk.step);
  w.u32(chunk.input_frames);
  for (int i = 0; i < 3; ++i) w.u32(0);  // reserved
  w.u32(crc32(w.data().data(), w.size()));
  return w.take();
}

bool parse_chunk_record(const std::uint8_t* p, ChunkInfo& chunk) {
  ByteReader r(p, kChunkRecordSize, "chunk record");
  if (r.u32() != kChunkMagic) return false;
  chunk.first = r.u32();
  chunk.step = r.u32();
  chunk.input_frames = r.u32();
  bool reserved_zero = true;
  for (int i = 0; i < 3; ++i) reserved_zero = r.u32() == 0 && reserved_zero;
  return r.u32() == crc32(p, kChunkRecordSize - 4) && reserved_zero && chunk.step >= 1;
}

std::vector<std::uint8_t> segment_header_bytes(const SegmentHeader& h) {
  ByteWriter w;
  w.u32(kSegmentMagic);
  w.u32(h.index);
  w.u32(h.first_frame);
  w.u32(h.frames);
  w.u32(h.payload);
  w.u32(h.crc);
  w.u32(crc32(w.data().data(), w.size()));
  return w.take();
}

bool parse_segment_header(const std::uint8_t* p, SegmentHeader& h) {
  ByteReader r(p, kSegmentHeaderSize, "segment header");
  if (r.u32() != kSegmentMagic) return false;
  h.index = r.u32();
  h.first_frame = r.u32();
  h.frames = r.u32();
  h.payload = r.u32();
  h.crc = r.u32();
  return r.u32() == crc32(p, kSegmentHeaderSize - 4);
}

std::string hex32(std::uint32_t v) {
  static const char* digits = "0123456789abcdef";
  std::string out(8, '0');
  for (int i = 7; i >= 0; --i, v >>= 4) out[static_cast<std::size_t>(i)] = digits[v & 15u];
  return out;
}

std::string frames_text(std::uint32_t first, std::uint32_t count) {
  return count <= 1 ? "frame " + std::to_string(first)
                    : "frames " + std::to_string(first) + "-" + std::to_string(first + count - 1);
}

}  // namespace tempomesh::codec
