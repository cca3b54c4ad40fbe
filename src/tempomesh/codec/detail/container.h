// The .tmv container's layout (docs/FORMAT.md, "Layout"): header, segment
// headers and index, shared by the stream writer and reader. Private to the
// codec (not installed).
#pragma once

#include "tempomesh/codec/stream.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace tempomesh::codec {

inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'T', 'M', 'V', 0x0D, 0x0A, 0x1A, 0x0A};
inline constexpr std::size_t kHeaderSize = 112;
inline constexpr std::uint32_t kSegmentMagic = 0x47534D54;  // "TMSG"
inline constexpr std::uint32_t kIndexMagic = 0x58494D54;    // "TMIX"
inline constexpr std::uint32_t kChunkMagic = 0x4B434D54;    // "TMCK" (1.2)
inline constexpr std::size_t kChunkRecordSize = 32;
inline constexpr std::size_t kSegmentHeaderSize = 28;
inline constexpr std::size_t kIndexEntrySize = 28;
inline constexpr std::size_t kIndexEntrySizeTexture = 32;  // 1.1 with a texture track: + u32 texture offset
inline constexpr std::uint32_t kFlagUvs = 1;
inline constexpr std::uint32_t kFlagTexture = 2;  // 1.1: a texture track
/// The texture block's fixed part: u8 codec, u8 0, u16 width, u16 height, u16 0.
inline constexpr std::size_t kTextureBlockHeader = 8;
/// No segment payload is larger (a key frame of kMaxFaces faces codes to far less).
inline constexpr std::uint32_t kMaxPayload = 1u << 30;
/// Inter-frame residual step in fine grid units (what the writer uses).
inline constexpr std::uint32_t kQuant = 16;
/// Cells of the inter frames' motion lattice along the key's diagonal (the writer's choice).
inline constexpr double kLatticeCells = 12.0;

/// The header's bytes (112) for `info` and an index at `index_offset` (0: none).
std::vector<std::uint8_t> header_bytes(const StreamInfo& info, std::uint64_t index_offset,
                                       std::uint32_t index_size);

/// The chunk record's bytes (32).
std::vector<std::uint8_t> chunk_record_bytes(const ChunkInfo& chunk);
/// Parses the 32 bytes at `p`; false when the magic, a reserved field or the checksum is wrong.
bool parse_chunk_record(const std::uint8_t* p, ChunkInfo& chunk);

struct SegmentHeader {
  std::uint32_t index = 0, first_frame = 0, frames = 0, payload = 0, crc = 0;
};
std::vector<std::uint8_t> segment_header_bytes(const SegmentHeader& header);
/// Parses the 28 bytes at `p`; false when the magic or the checksum is wrong.
bool parse_segment_header(const std::uint8_t* p, SegmentHeader& header);

/// `v` as eight lower-case hex digits.
std::string hex32(std::uint32_t v);
/// "frame 5" or "frames 5-9".
std::string frames_text(std::uint32_t first, std::uint32_t count);

}  // namespace tempomesh::codec
