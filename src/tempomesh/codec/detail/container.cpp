#include "tempomesh/codec/detail/container.h"

#include "tempomesh/codec/detail/bytes.h"
#include "tempomesh/core/error.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace tempomesh::codec {

std::vector<std::uint8_t> header_bytes(const StreamInfo& info, std::uint64_t index_offset,
                                       std::uint32_t index_size) {
  ByteWriter w;
  w.bytes(kMagic.data(), kMagic.size());
  w.u16(kTmvVersionMajor);
  // The oldest minor version with what the stream uses.
  w.u16(info.has_sound() ? 3 : info.chunk ? 2 : info.has_texture() ? 1 : 0);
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

Header parse_header(const std::uint8_t* p, const std::string& name) {
  if (!std::equal(kMagic.begin(), kMagic.end(), p))
    throw DecodeError(name + ": not a .tmv stream (bad magic)");
  Header h;
  StreamInfo& info = h.info;
  ByteReader r(p, kHeaderSize, name + ": header");
  r.view(kMagic.size());
  info.version_major = r.u16();
  info.version_minor = r.u16();
  if (info.version_major != kTmvVersionMajor)
    throw DecodeError(name + ": unsupported format version " + std::to_string(info.version_major) + "." +
                      std::to_string(info.version_minor) + " (this decoder reads " +
                      std::to_string(kTmvVersionMajor) + ".x)");
  const std::uint32_t flags = r.u32();
  info.has_uvs = (flags & kFlagUvs) != 0;
  h.texture = (flags & kFlagTexture) != 0;
  const std::uint32_t known = kFlagUvs | (info.version_minor >= 1 ? kFlagTexture : 0u);
  if ((flags & ~known) != 0)  // reserved bits must be zero (a later minor version may use them)
    throw DecodeError(name + ": reserved header flags set (0x" + hex32(flags & ~known) +
                      "): damaged, or written by a newer encoder");
  info.frames = r.u32();
  info.segments = r.u32();
  info.fps = r.f64();
  info.tolerance = r.f64();
  for (int a = 0; a < 3; ++a) info.bbox_min[a] = r.f64();
  for (int a = 0; a < 3; ++a) info.bbox_max[a] = r.f64();
  h.index_offset = r.u64();
  h.index_size = r.u32();
  const std::uint8_t* units = r.view(8);
  info.units.assign(reinterpret_cast<const char*>(units), strnlen(reinterpret_cast<const char*>(units), 8));
  if (r.u32() != crc32(p, kHeaderSize - 4)) throw DecodeError(name + ": header damaged (checksum mismatch)");
  return h;
}

std::size_t index_size(std::size_t segments, bool texture) {
  return 12 + segments * (texture ? kIndexEntrySizeTexture : kIndexEntrySize);
}

std::vector<std::uint8_t> index_bytes(const std::vector<SegmentInfo>& segments, bool texture) {
  ByteWriter w;
  w.u32(kIndexMagic);
  w.u32(static_cast<std::uint32_t>(segments.size()));
  for (const SegmentInfo& s : segments) {
    w.u64(s.offset);
    w.u32(s.bytes);
    w.u32(s.first_frame);
    w.u32(s.frames);
    w.u32(s.vertices);
    w.u32(s.faces);
    if (texture) w.u32(s.texture_offset);
  }
  w.u32(crc32(w.data().data(), w.size()));
  return w.take();
}

std::optional<std::vector<SegmentInfo>> parse_index(const std::vector<std::uint8_t>& bytes, bool texture) {
  const std::size_t entry = texture ? kIndexEntrySizeTexture : kIndexEntrySize;
  if (bytes.size() < 12 || (bytes.size() - 12) % entry != 0) return std::nullopt;
  ByteReader x(bytes.data(), bytes.size(), "index");
  const std::uint32_t magic = x.u32(), count = x.u32();
  if (magic != kIndexMagic || count != (bytes.size() - 12) / entry ||
      crc32(bytes.data(), bytes.size() - 4) != ByteReader(bytes.data() + bytes.size() - 4, 4, "index").u32())
    return std::nullopt;
  std::vector<SegmentInfo> segments(count);
  for (SegmentInfo& s : segments) {
    s.offset = x.u64();
    s.bytes = x.u32();
    s.first_frame = x.u32();
    s.frames = x.u32();
    s.vertices = x.u32();
    s.faces = x.u32();
    if (texture) s.texture_offset = x.u32();
  }
  return segments;
}

std::vector<std::uint8_t> texture_block_bytes(std::uint32_t codec, int width, int height,
                                              const std::vector<std::vector<std::uint8_t>>& packets) {
  ByteWriter t;
  t.u8(static_cast<std::uint8_t>(codec));
  t.u8(0);
  t.u16(static_cast<std::uint16_t>(width));
  t.u16(static_cast<std::uint16_t>(height));
  t.u16(0);
  for (const auto& p : packets) {
    if (p.empty() || p.size() > kMaxPayload)
      throw Error("stream writer: an empty or oversized texture packet");
    t.u32(static_cast<std::uint32_t>(p.size()));
    t.bytes(p);
  }
  return t.take();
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

namespace tempomesh {

using namespace codec;

namespace {

/// The block's fixed part: codec, picture size, reserved bytes.
SegmentTexture texture_block_head(ByteReader& r, std::size_t size, const std::string& what) {
  if (size < kTextureBlockHeader) throw DecodeError(what + ": truncated");
  SegmentTexture t;
  t.codec = r.u8();
  const std::uint8_t zero = r.u8();
  t.width = r.u16();
  t.height = r.u16();
  const std::uint16_t zero2 = r.u16();
  if (zero != 0 || zero2 != 0) throw DecodeError(what + ": reserved bytes set");
  if (t.codec != kTextureCodecAv1 && t.codec != kTextureCodecVp9)
    throw DecodeError(what + ": unknown codec " + std::to_string(t.codec));
  if (t.width < 2 || t.height < 2 || t.width > kMaxTextureSide || t.height > kMaxTextureSide)
    throw DecodeError(what + ": a picture of " + std::to_string(t.width) + "x" + std::to_string(t.height));
  return t;
}

}  // namespace

TextureBlockLayout texture_block_layout(const std::uint8_t* data, std::size_t size, std::uint32_t first_frame,
                                        std::uint32_t frames, const std::string& what) {
  ByteReader r(data, size, what);
  const SegmentTexture head = texture_block_head(r, size, what);
  TextureBlockLayout t{head.codec, head.width, head.height, {}};
  if (frames > size / 4) throw DecodeError(what + ": more frames than the block can hold");
  t.packets.reserve(frames);
  for (std::uint32_t k = 0; k < frames; ++k) {
    if (r.left() < 4) throw DecodeError(what + ": truncated at frame " + std::to_string(first_frame + k));
    const std::uint32_t n = r.u32();
    if (n == 0 || n > r.left())
      throw DecodeError(what + ": packet of frame " + std::to_string(first_frame + k) + " has " +
                        std::to_string(n) + " bytes, " + std::to_string(r.left()) + " left");
    t.packets.emplace_back(r.position(), n);
    r.view(n);
  }
  if (r.left() != 0)
    throw DecodeError(what + ": " + std::to_string(r.left()) + " unexpected bytes after the last packet");
  return t;
}

namespace {

std::vector<std::uint8_t> sound_header_bytes(const SoundBlockHeader& h) {
  ByteWriter w;
  w.u32(kSoundMagic);
  w.u32(h.segment);
  w.u32(h.first_frame);
  w.u32(h.frames);
  w.u64(h.first_sample);
  w.u32(h.samples);
  w.u32(h.payload);
  w.u32(h.crc);
  w.u32(crc32(w.data().data(), w.size()));
  return w.take();
}

}  // namespace

std::vector<std::uint8_t> sound_block_bytes(const SegmentSound& sound, std::uint32_t segment,
                                            std::uint32_t first_frame, std::uint32_t frames) {
  if (sound.codec != kSoundCodecOpus)
    throw Error("stream writer: unknown sound codec " + std::to_string(sound.codec));
  if (sound.channels < 1 || sound.channels > kMaxSoundChannels || sound.rate != kSoundRate)
    throw Error("stream writer: sound of " + std::to_string(sound.channels) + " channels at " +
                std::to_string(sound.rate) + " Hz (the format takes 1 or 2 at 48000)");
  if (std::uint64_t{sound.skip} + sound.samples >
      std::uint64_t{kMaxSoundPacketSamples} * sound.packets.size())
    throw Error("stream writer: a segment's sound packets are too few for its samples");
  if (sound.samples > kMaxSoundBlockSamples || sound.skip > kMaxSoundSkip)
    throw Error("stream writer: a segment's sound is longer than 2 minutes (shorten the key-frame groups)");
  ByteWriter p;
  p.u8(static_cast<std::uint8_t>(sound.codec));
  p.u8(static_cast<std::uint8_t>(sound.channels));
  p.u16(0);
  p.u32(static_cast<std::uint32_t>(sound.rate));
  p.u32(sound.skip);
  p.u32(static_cast<std::uint32_t>(sound.packets.size()));
  for (const auto& packet : sound.packets) {
    if (packet.empty() || packet.size() > kMaxSoundPacket)
      throw Error("stream writer: an empty or oversized sound packet");
    p.u16(static_cast<std::uint16_t>(packet.size()));
    p.bytes(packet);
  }
  if (p.size() > kMaxPayload) throw Error("stream writer: a segment's sound is too long");
  const SoundBlockHeader h{segment,
                           first_frame,
                           frames,
                           sound.first_sample,
                           sound.samples,
                           static_cast<std::uint32_t>(p.size()),
                           crc32(p.data().data(), p.size())};
  std::vector<std::uint8_t> block = sound_header_bytes(h);
  block.insert(block.end(), p.data().begin(), p.data().end());
  return block;
}

std::vector<std::uint8_t> renumber_sound_block(std::vector<std::uint8_t> block, std::uint32_t segment,
                                               std::uint32_t first_frame, std::uint64_t first_sample) {
  SoundBlockHeader h;
  if (block.size() < kSoundBlockHeaderSize || !parse_sound_block_header(block.data(), h))
    throw DecodeError("sound block: damaged header (segment " + std::to_string(segment) + ")");
  h.segment = segment;
  h.first_frame = first_frame;
  h.first_sample = first_sample;
  const std::vector<std::uint8_t> header = sound_header_bytes(h);
  std::copy(header.begin(), header.end(), block.begin());
  return block;
}

bool parse_sound_block_header(const std::uint8_t* p, SoundBlockHeader& h) {
  ByteReader r(p, kSoundBlockHeaderSize, "sound block header");
  if (r.u32() != kSoundMagic) return false;
  h.segment = r.u32();
  h.first_frame = r.u32();
  h.frames = r.u32();
  h.first_sample = r.u64();
  h.samples = r.u32();
  h.payload = r.u32();
  h.crc = r.u32();
  return r.u32() == crc32(p, kSoundBlockHeaderSize - 4) && h.payload <= kMaxPayload;
}

namespace {

/// A sound payload's layout: its fixed part into `sound`, its packets' places (offsets from
/// `data`) into `packets`, every count checked.
void sound_payload_layout(const std::uint8_t* data, std::size_t size, const SoundBlockHeader& header,
                          const std::string& what, SegmentSound& s,
                          std::vector<std::pair<std::size_t, std::size_t>>& packets) {
  if (size != header.payload)
    throw DecodeError(what + ": " + std::to_string(size) + " bytes where the header says " +
                      std::to_string(header.payload));
  if (crc32(data, size) != header.crc) throw DecodeError(what + ": damaged (checksum mismatch)");
  if (size < kSoundPayloadHeader) throw DecodeError(what + ": truncated");
  ByteReader r(data, size, what);
  s.codec = r.u8();
  s.channels = r.u8();
  const std::uint16_t zero = r.u16();
  s.rate = static_cast<int>(r.u32());
  s.skip = r.u32();
  const std::uint32_t count = r.u32();
  s.first_sample = header.first_sample;
  s.samples = header.samples;
  if (zero != 0) throw DecodeError(what + ": reserved bytes set");
  if (s.codec != kSoundCodecOpus)
    throw DecodeError(what + ": unknown sound codec " + std::to_string(s.codec));
  if (s.channels < 1 || s.channels > kMaxSoundChannels || s.rate != kSoundRate)
    throw DecodeError(what + ": " + std::to_string(s.channels) + " channels at " + std::to_string(s.rate) +
                      " Hz (the format takes 1 or 2 at 48000)");
  if (count > r.left() / 3) throw DecodeError(what + ": more packets than the block can hold");
  if (s.samples > kMaxSoundBlockSamples || s.skip > kMaxSoundSkip)
    throw DecodeError(what + ": " + std::to_string(s.samples) + " samples after " + std::to_string(s.skip) +
                      " skipped (at most " + std::to_string(kMaxSoundBlockSamples) + " after " +
                      std::to_string(kMaxSoundSkip) + ")");
  if (std::uint64_t{s.skip} + s.samples > std::uint64_t{kMaxSoundPacketSamples} * count)
    throw DecodeError(what + ": " + std::to_string(count) + " packets cannot hold " +
                      std::to_string(std::uint64_t{s.skip} + s.samples) + " samples");
  packets.reserve(count);
  for (std::uint32_t k = 0; k < count; ++k) {
    if (r.left() < 2) throw DecodeError(what + ": truncated at packet " + std::to_string(k));
    const std::uint16_t n = r.u16();
    if (n == 0 || n > r.left())
      throw DecodeError(what + ": packet " + std::to_string(k) + " has " + std::to_string(n) + " bytes, " +
                        std::to_string(r.left()) + " left");
    packets.emplace_back(static_cast<std::size_t>(r.position()), n);
    r.view(n);
  }
  if (r.left() != 0)
    throw DecodeError(what + ": " + std::to_string(r.left()) + " unexpected bytes after the last packet");
}

}  // namespace

SoundBlockLayout sound_block_layout(const std::uint8_t* data, std::size_t size, const std::string& what) {
  SoundBlockLayout out;
  if (size < kSoundBlockHeaderSize || !parse_sound_block_header(data, out.header))
    throw DecodeError(what + ": not a sound block, or its header is damaged");
  sound_payload_layout(data + kSoundBlockHeaderSize, size - kSoundBlockHeaderSize, out.header, what,
                       out.sound, out.packets);
  for (auto& p : out.packets) p.first += kSoundBlockHeaderSize;
  return out;
}

SegmentSound parse_sound_block(const std::uint8_t* data, std::size_t size, const std::string& what) {
  SoundBlockHeader h;
  if (size < kSoundBlockHeaderSize || !parse_sound_block_header(data, h))
    throw DecodeError(what + ": not a sound block, or its header is damaged");
  return parse_sound_payload(data + kSoundBlockHeaderSize, size - kSoundBlockHeaderSize, h, what);
}

SegmentSound parse_sound_payload(const std::uint8_t* data, std::size_t size, const SoundBlockHeader& header,
                                 const std::string& what) {
  SegmentSound s;
  std::vector<std::pair<std::size_t, std::size_t>> packets;
  sound_payload_layout(data, size, header, what, s, packets);
  s.packets.reserve(packets.size());
  for (const auto& [offset, n] : packets) s.packets.emplace_back(data + offset, data + offset + n);
  return s;
}

SegmentTexture parse_texture_block(const std::uint8_t* data, std::size_t size, std::uint32_t first_frame,
                                   std::uint32_t frames, const std::string& what, bool packets) {
  if (!packets) {
    ByteReader r(data, size, what);
    return texture_block_head(r, size, what);
  }
  const TextureBlockLayout layout = texture_block_layout(data, size, first_frame, frames, what);
  SegmentTexture t{layout.codec, layout.width, layout.height, {}};
  t.packets.reserve(layout.packets.size());
  for (const auto& [offset, n] : layout.packets) t.packets.emplace_back(data + offset, data + offset + n);
  return t;
}

}  // namespace tempomesh
