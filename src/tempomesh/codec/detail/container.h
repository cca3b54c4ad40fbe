// The .tmv container's layout (docs/FORMAT.md, "Layout"): header, segment
// headers and index, shared by the stream writer and reader. Private to the
// codec (not installed).
#pragma once

#include "tempomesh/codec/stream.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh::codec {

inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'T', 'M', 'V', 0x0D, 0x0A, 0x1A, 0x0A};
inline constexpr std::size_t kHeaderSize = 112;
inline constexpr std::uint32_t kSegmentMagic = 0x47534D54;  // "TMSG"
inline constexpr std::uint32_t kIndexMagic = 0x58494D54;    // "TMIX"
inline constexpr std::uint32_t kChunkMagic = 0x4B434D54;    // "TMCK" (1.2)
inline constexpr std::size_t kChunkRecordSize = 32;
inline constexpr std::uint32_t kSoundMagic = 0x55414D54;  // "TMAU" (1.3)
/// A sound block payload's fixed part: u8 codec, u8 channels, u16 0, u32 rate, u32 skip, u32 packets.
inline constexpr std::size_t kSoundPayloadHeader = 16;
/// Longest sound packet the format takes (bytes; RFC 6716's longest frame is 1275).
inline constexpr std::size_t kMaxSoundPacket = 65535;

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

/// What a header says: the stream's description (`indexed`, `segments` and the texture track's
/// size are the reader's to find) and where its index lies.
struct Header {
  StreamInfo info;
  bool texture = false;  ///< The texture-track flag.
  std::uint64_t index_offset = 0;
  std::uint32_t index_size = 0;
};
/// Parses the 112 bytes at `p`. Throws DecodeError starting with `name` on a bad magic, a major
/// version this reader does not read, reserved flags set or a checksum mismatch.
Header parse_header(const std::uint8_t* p, const std::string& name);

/// The index's bytes: its magic, the count, one entry per segment (offset, bytes, first frame,
/// frames, key vertices, key faces; with a texture track its texture block's offset), the checksum.
std::vector<std::uint8_t> index_bytes(const std::vector<SegmentInfo>& segments, bool texture);
/// The entries of the index `bytes`; none when its magic, size or checksum is wrong (what the
/// entries say is the reader's to check).
std::optional<std::vector<SegmentInfo>> parse_index(const std::vector<std::uint8_t>& bytes, bool texture);
/// The index's size for `segments` entries.
std::size_t index_size(std::size_t segments, bool texture);

/// A texture block's bytes (docs/FORMAT.md, "Texture block"): codec, picture size, and per frame
/// its packet's size and bytes. Throws Error on an empty or oversized packet. (The block is read
/// by `parse_texture_block`, codec/stream.h.)
std::vector<std::uint8_t> texture_block_bytes(std::uint32_t codec, int width, int height,
                                              const std::vector<std::vector<std::uint8_t>>& packets);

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
