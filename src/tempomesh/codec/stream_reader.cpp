#include "tempomesh/codec/stream.h"

#include "tempomesh/codec/detail/bytes.h"
#include "tempomesh/codec/detail/container.h"
#include "tempomesh/codec/inter_coder.h"
#include "tempomesh/core/files.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

namespace tempomesh {

using namespace codec;

StreamReader StreamReader::open(const std::filesystem::path& path) {
  StreamReader r;
  r.name_ = path.string();
  check_regular_file(path);  // a FIFO would block, a device read forever
  r.file_ = std::make_shared<std::ifstream>(path, std::ios::binary);
  if (!*r.file_) throw IoError(r.name_ + ": cannot open the file");
  r.file_->seekg(0, std::ios::end);
  r.size_ = static_cast<std::uint64_t>(r.file_->tellg());
  r.load();
  return r;
}

StreamReader StreamReader::from_memory(std::vector<std::uint8_t> bytes, std::string name) {
  StreamReader r;
  r.name_ = std::move(name);
  r.memory_ = std::move(bytes);
  r.size_ = r.memory_.size();
  r.load();
  return r;
}

std::vector<std::uint8_t> StreamReader::read(std::uint64_t offset, std::uint64_t size,
                                             const std::string& what) const {
  if (offset > size_ || size > size_ - offset)
    throw DecodeError(name_ + ": " + what + ": truncated (" + std::to_string(size) + " bytes at offset " +
                      std::to_string(offset) + ", the file has " + std::to_string(size_) + ")");
  std::vector<std::uint8_t> out(static_cast<std::size_t>(size));
  if (size == 0) return out;
  if (file_) {
    file_->clear();
    file_->seekg(static_cast<std::streamoff>(offset));
    file_->read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(size));
    if (!*file_) throw IoError(name_ + ": read failed");
  } else {
    std::memcpy(out.data(), memory_.data() + offset, static_cast<std::size_t>(size));
  }
  return out;
}

void StreamReader::load() {
  if (size_ < kHeaderSize) {
    if (size_ >= kMagic.size() || size_ == 0) {
      const std::vector<std::uint8_t> head = read(0, std::min<std::uint64_t>(size_, kMagic.size()), "header");
      if (head.size() < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), head.begin()))
        throw DecodeError(name_ + ": not a .tmv stream (bad magic)");
    }
    throw DecodeError(name_ + ": header truncated (" + std::to_string(size_) + " bytes)");
  }
  const std::vector<std::uint8_t> head = read(0, kHeaderSize, "header");
  const Header h = parse_header(head.data(), name_);
  info_ = h.info;
  const bool texture = h.texture;
  const std::uint64_t index_offset = h.index_offset;
  const std::uint32_t index_size = h.index_size;

  // The index, when the header points to one that is whole.
  bool indexed = false;
  if (index_offset >= kHeaderSize && index_size >= 12 && index_offset <= size_ &&
      index_size <= size_ - index_offset) {
    const auto index = parse_index(read(index_offset, index_size, "index"), texture);
    if (index) {
      std::uint64_t next_frame = 0;
      for (const SegmentInfo& s : *index) {
        if (s.first_frame != next_frame || s.frames == 0 || s.offset > size_ || s.bytes > size_ - s.offset ||
            (texture && (s.texture_offset < kSegmentHeaderSize + 8 || s.texture_offset > s.bytes)))
          break;
        next_frame += s.frames;
        segments_.push_back(s);
      }
      indexed =
          segments_.size() == index->size() && next_frame == info_.frames && index->size() == info_.segments;
    }
  }
  if (!indexed) {
    segments_.clear();
    scan();
  }
  info_.indexed = indexed;
  // 1.2: the chunk record just before the index (a damaged one is treated as none).
  if (indexed && info_.version_minor >= 2 && index_offset >= kHeaderSize + kChunkRecordSize) {
    const std::vector<std::uint8_t> record =
        read(index_offset - kChunkRecordSize, kChunkRecordSize, "chunk record");
    ChunkInfo chunk;
    if (parse_chunk_record(record.data(), chunk)) info_.chunk = chunk;
  }
  if (texture) {
    // The track's codec and size: from the first whole segment's texture block
    // (all segments must agree, `segment_texture` checks). With every segment
    // damaged they stay unknown (0) and each segment reports its damage.
    info_.texture.codec = kTextureCodecAv1;  // provisional: lets segment_texture_header read
    for (std::size_t i = 0; i < segments_.size(); ++i) {
      try {
        const SegmentTexture t = segment_texture_header(i);
        info_.texture.codec = t.codec;
        info_.texture.width = t.width;
        info_.texture.height = t.height;
        break;
      } catch (const DecodeError&) {
        continue;
      }
    }
    if (indexed)
      for (const SegmentInfo& s : segments_) info_.texture.bytes += s.bytes - s.texture_offset;
  }
  if (info_.version_minor >= 3) load_sound();
}

void StreamReader::load_sound() {
  // Each segment's sound block follows it; one whose header is damaged, or that names other
  // frames, is left as none (decoding that segment's sound says so).
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    SegmentInfo& s = segments_[i];
    const std::uint64_t at = s.offset + s.bytes;
    if (at > size_ || size_ - at < kSoundBlockHeaderSize + kSoundPayloadHeader) continue;
    const std::vector<std::uint8_t> head =
        read(at, kSoundBlockHeaderSize + kSoundPayloadHeader, "sound block");
    SoundBlockHeader h;
    if (!parse_sound_block_header(head.data(), h) || h.first_frame != s.first_frame || h.frames != s.frames ||
        h.payload > size_ - at - kSoundBlockHeaderSize || h.payload < kSoundPayloadHeader)
      continue;
    // Its samples must be its frames' time span (to a sample or two: a joined chunk's spans
    // come from its input's frame times), which bounds what decoding it may allocate.
    const auto span = [&](std::uint64_t frame) {
      return static_cast<double>(frame) * kSoundRate / (info_.fps > 0 ? info_.fps : 30.0);
    };
    const double expected =
        std::round(span(std::uint64_t{h.first_frame} + h.frames)) - std::round(span(h.first_frame));
    if (h.samples > kMaxSoundBlockSamples || std::abs(static_cast<double>(h.samples) - expected) > 2.0)
      continue;
    s.sound_bytes = static_cast<std::uint32_t>(kSoundBlockHeaderSize + h.payload);
    s.sound_first_sample = h.first_sample;
    s.sound_samples = h.samples;
    if (info_.sound.codec == 0) {
      // The track's codec and channels: from the first block that is whole (its checksum
      // holds), so that one damaged byte does not stand for the track (every block must agree).
      try {
        const std::vector<std::uint8_t> whole = read(at, s.sound_bytes, "sound block");
        const SegmentSound first =
            parse_sound_payload(whole.data() + kSoundBlockHeaderSize, h.payload, h, name_);
        info_.sound.codec = first.codec;
        info_.sound.channels = first.channels;
        info_.sound.rate = first.rate;
      } catch (const DecodeError&) {
        s.sound_bytes = 0;  // damaged: this segment's sound is missing
        continue;
      }
    }
    info_.sound.samples += h.samples;
    info_.sound.bytes += s.sound_bytes;
  }
}

std::vector<std::uint8_t> StreamReader::sound_block(std::size_t i) const {
  if (!info_.has_sound()) return {};
  if (i >= segments_.size()) throw DecodeError(name_ + ": no segment " + std::to_string(i));
  const SegmentInfo& s = segments_[i];
  const std::string what =
      name_ + ": segment " + std::to_string(i) + " (" + frames_text(s.first_frame, s.frames) + ")'s sound";
  if (s.sound_bytes == 0) throw DecodeError(what + ": missing or damaged");
  std::vector<std::uint8_t> block = read(s.offset + s.bytes, s.sound_bytes, what);
  SoundBlockHeader h;
  if (!parse_sound_block_header(block.data(), h)) throw DecodeError(what + ": damaged header");
  const SegmentSound sound = parse_sound_payload(block.data() + kSoundBlockHeaderSize,
                                                 block.size() - kSoundBlockHeaderSize, h, what);
  if (sound.channels != info_.sound.channels || sound.codec != info_.sound.codec)
    throw DecodeError(what + ": " + std::to_string(sound.channels) + " channels where the track has " +
                      std::to_string(info_.sound.channels));
  return block;
}

SegmentSound StreamReader::segment_sound(std::size_t i) const {
  if (!info_.has_sound()) throw DecodeError(name_ + ": the stream has no sound track");
  const std::vector<std::uint8_t> block = sound_block(i);
  SoundBlockHeader h;
  parse_sound_block_header(block.data(), h);
  return parse_sound_payload(block.data() + kSoundBlockHeaderSize, block.size() - kSoundBlockHeaderSize, h,
                             name_ + ": segment " + std::to_string(i) + "'s sound");
}

void StreamReader::scan() {
  // Walk the segments from the header on; after a damaged header, look for the
  // next segment magic whose header checksum holds. The file is read through
  // one window that only moves forward, so resynchronising costs time linear
  // in the file's size however often the data repeats the magic (each false
  // magic once re-read 64 KB).
  constexpr std::uint64_t kChunk = 1 << 16;
  std::uint64_t window_start = 0;
  std::vector<std::uint8_t> window;
  // `n` bytes at `at` (within the file), from the window when it holds them.
  const auto bytes_at = [&](std::uint64_t at, std::uint64_t n) -> const std::uint8_t* {
    if (at < window_start || at + n > window_start + window.size()) {
      window = read(at, std::min<std::uint64_t>(std::max(n, kChunk), size_ - at), "scan");
      window_start = at;
    }
    return window.data() + (at - window_start);
  };
  std::uint64_t pos = kHeaderSize;
  std::uint64_t frames = 0;  // past the last segment found
  while (pos + kSegmentHeaderSize <= size_) {
    const std::uint8_t* h = bytes_at(pos, kSegmentHeaderSize);
    SegmentHeader sh;
    if (parse_segment_header(h, sh)) {
      if (sh.first_frame < frames)
        throw DecodeError(name_ + ": the segment at offset " + std::to_string(pos) + " claims " +
                          frames_text(sh.first_frame, sh.frames) + ", which an earlier segment holds " +
                          "(segments must follow each other without overlap)");
      SegmentInfo s;
      s.offset = pos;
      s.first_frame = sh.first_frame;
      s.frames = sh.frames;
      frames = std::uint64_t{sh.first_frame} + sh.frames;
      if (frames > std::numeric_limits<std::uint32_t>::max())
        throw DecodeError(name_ + ": the segment at offset " + std::to_string(pos) + " ends past frame 2^32");
      if (sh.payload > size_ - pos - kSegmentHeaderSize) {
        // A whole header whose payload was cut off: decoding it reports the truncation.
        s.bytes = static_cast<std::uint32_t>(size_ - pos);
        segments_.push_back(s);
        break;
      }
      s.bytes = static_cast<std::uint32_t>(kSegmentHeaderSize + sh.payload);
      // Key counts: the first bytes of the key block.
      if (sh.payload >= 16) {
        ByteReader kr(bytes_at(pos + kSegmentHeaderSize + 4, 8), 8, "key header");
        s.vertices = kr.u32();
        s.faces = kr.u32();
      }
      segments_.push_back(s);
      pos += s.bytes;
      continue;
    }
    // Resynchronise: the next occurrence of the magic, searched in the window.
    bool found = false;
    for (std::uint64_t at = pos + 1; at + kSegmentHeaderSize <= size_ && !found;) {
      if (at < window_start || at + 4 > window_start + window.size()) bytes_at(at, 4);
      const std::uint8_t* b = window.data() + (at - window_start);
      const std::uint64_t n = window_start + window.size() - at;
      std::uint64_t i = 0;
      for (; i + 4 <= n; ++i)
        if (b[i] == 'T' && b[i + 1] == 'M' && b[i + 2] == 'S' && b[i + 3] == 'G') {
          pos = at + i;
          found = true;
          break;
        }
      at += i;  // the last 3 bytes are searched again with the next window
    }
    if (!found) break;
  }
  if (info_.frames == 0) info_.frames = static_cast<std::uint32_t>(frames);
  info_.segments = static_cast<std::uint32_t>(segments_.size());
}

SegmentHeader StreamReader::checked_header(std::size_t i, std::string& what) const {
  if (i >= segments_.size()) throw DecodeError(name_ + ": no segment " + std::to_string(i));
  const SegmentInfo& s = segments_[i];
  what = name_ + ": segment " + std::to_string(i) + " (" + frames_text(s.first_frame, s.frames) + ")";
  if (s.bytes < kSegmentHeaderSize) throw DecodeError(what + ": truncated");
  const std::vector<std::uint8_t> hb = read(s.offset, kSegmentHeaderSize, "segment " + std::to_string(i));
  SegmentHeader h;
  if (!parse_segment_header(hb.data(), h)) throw DecodeError(what + ": segment header damaged");
  if (h.first_frame != s.first_frame || h.frames != s.frames)
    throw DecodeError(what + ": header disagrees with the index");
  if (h.payload > kMaxPayload || h.payload > size_ - s.offset - kSegmentHeaderSize)
    throw DecodeError(what + ": truncated (payload of " + std::to_string(h.payload) + " bytes, " +
                      std::to_string(size_ - s.offset - kSegmentHeaderSize) + " left in the file)");
  return h;
}

std::vector<std::uint8_t> StreamReader::payload(std::size_t i, std::string& what) const {
  const SegmentHeader h = checked_header(i, what);
  std::vector<std::uint8_t> payload = read(segments_[i].offset + kSegmentHeaderSize, h.payload, what);
  if (crc32(payload.data(), payload.size()) != h.crc)
    throw DecodeError(what + ": checksum mismatch (damaged)");
  if (h.frames == 0 || h.frames > payload.size() / 4)
    throw DecodeError(what + ": frame count exceeds the payload");
  return payload;
}

namespace {

/// Walks a segment payload's geometry blocks (key, then one per inter frame)
/// and returns the reader at what follows them.
void skip_geometry(ByteReader& r, std::uint32_t frames, const std::string& what) {
  for (std::uint32_t k = 0; k < frames; ++k) {
    if (r.left() < 4) throw DecodeError(what + ": truncated before the texture block");
    const std::uint32_t size = r.u32();
    if (size > r.left())
      throw DecodeError(what + ": truncated block (" + std::to_string(size) + " bytes, " +
                        std::to_string(r.left()) + " left)");
    r.view(size);
  }
}

}  // namespace

SegmentFiles StreamReader::segment_files(std::size_t i, const Vec3& bbox_min, const Vec3& bbox_max) const {
  std::string what;
  const std::vector<std::uint8_t> all = payload(i, what);
  const SegmentInfo& s = segments_[i];
  ByteReader r(all.data(), all.size(), what);
  skip_geometry(r, s.frames, what);
  const std::size_t geometry_size = r.position();
  SegmentFiles out;
  if (info_.has_texture()) {
    (void)parse_texture(all, i, what, /*packets=*/true);  // checks the block as a reader of it would
    out.texture.assign(all.begin() + static_cast<std::ptrdiff_t>(geometry_size) + 4, all.end());
  } else if (geometry_size != all.size()) {
    throw DecodeError(what + ": " + std::to_string(all.size() - geometry_size) +
                      " bytes after the last frame");
  }
  // The geometry stream: header, the segment renumbered from frame 0, an index of one entry.
  SegmentHeader h;
  h.index = 0;
  h.first_frame = 0;
  h.frames = s.frames;
  h.payload = static_cast<std::uint32_t>(geometry_size);
  h.crc = crc32(all.data(), geometry_size);
  const std::vector<std::uint8_t> segment = segment_header_bytes(h);
  SegmentInfo entry = s;
  entry.offset = kHeaderSize;
  entry.bytes = static_cast<std::uint32_t>(kSegmentHeaderSize + geometry_size);
  entry.first_frame = 0;
  const std::vector<std::uint8_t> index = index_bytes({entry}, false);
  StreamInfo info = info_;
  info.texture = {};
  info.chunk.reset();
  info.sound = {};  // a package's geometry file holds no sound (the package's own files do)
  info.frames = s.frames;
  info.segments = 1;
  info.bbox_min = bbox_min;
  info.bbox_max = bbox_max;
  const std::uint64_t index_offset = kHeaderSize + kSegmentHeaderSize + geometry_size;
  out.geometry = header_bytes(info, index_offset, static_cast<std::uint32_t>(index.size()));
  out.geometry.insert(out.geometry.end(), segment.begin(), segment.end());
  out.geometry.insert(out.geometry.end(), all.begin(),
                      all.begin() + static_cast<std::ptrdiff_t>(geometry_size));
  out.geometry.insert(out.geometry.end(), index.begin(), index.end());
  return out;
}

std::vector<std::uint8_t> StreamReader::segment_bytes(std::size_t i) const {
  std::string what;
  std::vector<std::uint8_t> bytes = payload(i, what);
  const std::vector<std::uint8_t> header = read(segments_[i].offset, kSegmentHeaderSize, what);
  bytes.insert(bytes.begin(), header.begin(), header.end());
  return bytes;
}

SegmentTexture StreamReader::parse_texture(const std::vector<std::uint8_t>& payload, std::size_t i,
                                           const std::string& what, bool packets) const {
  if (!info_.has_texture()) throw DecodeError(name_ + ": the stream has no texture track");
  const SegmentInfo& s = segments_[i];
  ByteReader r(payload.data(), payload.size(), what);
  skip_geometry(r, s.frames, what);
  const std::string twhat = what + ", texture";
  if (r.left() < 4) throw DecodeError(twhat + ": missing");
  const std::uint32_t size = r.u32();
  if (size != r.left())
    throw DecodeError(twhat + ": block of " + std::to_string(size) + " bytes, " + std::to_string(r.left()) +
                      " left in the segment");
  if (s.texture_offset != 0 && s.texture_offset != kSegmentHeaderSize + (payload.size() - r.left()))
    throw DecodeError(twhat + ": the index puts it elsewhere");
  SegmentTexture t = parse_texture_block(payload.data() + (payload.size() - r.left()), size, s.first_frame,
                                         s.frames, twhat, packets);
  if (info_.texture.width != 0 &&
      (t.codec != info_.texture.codec || t.width != info_.texture.width || t.height != info_.texture.height))
    throw DecodeError(twhat + ": codec or size differs from the track's");
  return t;
}

SegmentTexture StreamReader::segment_texture_header(std::size_t i) const {
  std::string what;
  const std::vector<std::uint8_t> p = payload(i, what);
  return parse_texture(p, i, what, false);
}

SegmentTexture StreamReader::segment_texture(std::size_t i) const {
  std::string what;
  const std::vector<std::uint8_t> p = payload(i, what);
  return parse_texture(p, i, what, true);
}

std::string StreamReader::key_texture(std::size_t i) const {
  std::string what;
  const std::uint32_t size = checked_header(i, what).payload;
  // The key block's size, its fixed fields (80 bytes) and the reference (u16 length, at most 65 535).
  const std::uint32_t prefix = std::min<std::uint32_t>(size, 4 + 80 + 2 + 65535);
  const std::vector<std::uint8_t> head = read(segments_[i].offset + kSegmentHeaderSize, prefix, what);
  ByteReader r(head.data(), head.size(), what);
  const std::uint32_t key_size = r.u32();
  const auto available = static_cast<std::uint32_t>(std::min<std::size_t>(key_size, r.left()));
  return key_texture_reference(r.view(available), available,
                               what + ", key frame " + std::to_string(segments_[i].first_frame));
}

std::string StreamReader::resolve_texture(const std::string& reference) const {
  if (reference.empty() || !memory_.empty()) return reference;
  return (std::filesystem::path(name_).parent_path() / reference).lexically_normal().string();
}

void StreamReader::decode_segment_grid(std::size_t i, const GridSink& sink, std::size_t first,
                                       std::size_t last) const {
  std::string what;
  const std::vector<std::uint8_t> payload = this->payload(i, what);
  SegmentHeader h;
  h.first_frame = segments_[i].first_frame;
  h.frames = segments_[i].frames;
  ByteReader r(payload.data(), payload.size(), what);
  const std::uint32_t key_size = r.u32();
  const std::uint8_t* key_data = r.view(key_size);
  const QuantizedKey key =
      decode_key(key_data, key_size, what + ", key frame " + std::to_string(h.first_frame));
  const std::size_t f0 = h.first_frame;
  if (f0 >= first && f0 <= last) sink(f0, key, key.positions);
  std::optional<InterDecoder> inter;
  try {
    inter.emplace(key);
  } catch (const DecodeError& e) {
    throw DecodeError(what + ": " + e.what());
  }
  for (std::uint32_t k = 1; k < h.frames; ++k) {
    const std::size_t frame = f0 + k;
    if (frame > last) return;
    const std::string fwhat = what + ", frame " + std::to_string(frame);
    const std::uint32_t size = ByteReader(r.view(4), 4, fwhat).u32();
    if (size > r.left())
      throw DecodeError(fwhat + ": truncated block (" + std::to_string(size) + " bytes, " +
                        std::to_string(r.left()) + " left)");
    const std::vector<IVec3>& q = inter->decode(r.view(size), size, fwhat);
    if (frame >= first) sink(frame, key, q);
  }
  if (info_.has_texture()) return;  // the texture block follows (segment_texture)
  if (r.left() != 0)
    throw DecodeError(what + ": " + std::to_string(r.left()) + " unexpected bytes after the last frame");
}

void StreamReader::decode_segment(std::size_t i, const std::function<void(std::size_t, const Mesh&)>& sink,
                                  std::size_t first, std::size_t last) const {
  Mesh mesh;
  decode_segment_grid(
      i,
      [&](std::size_t frame, const QuantizedKey& key, const std::vector<IVec3>& positions) {
        if (mesh.faces.empty()) {
          mesh = to_mesh(key, positions);
          if (!mesh.texture_path.empty()) mesh.texture_path = resolve_texture(mesh.texture_path);
        } else {
          for (std::size_t v = 0; v < positions.size(); ++v) mesh.positions[v] = key.grid.point(positions[v]);
        }
        sink(frame, mesh);
      },
      first, last);
}

std::size_t StreamReader::decode(
    const std::function<void(std::size_t, const Mesh&)>& sink, const DecodeOptions& options,
    const std::function<void(const SegmentInfo&, const DecodeError&)>& on_damage) const {
  std::size_t count = 0;
  auto counting = [&](std::size_t f, const Mesh& m) {
    ++count;
    sink(f, m);
  };
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const SegmentInfo& s = segments_[i];
    const std::size_t a = s.first_frame, b = a + s.frames - 1;
    if (b < options.first || a > options.last) continue;
    try {
      decode_segment(i, counting, options.first, options.last);
    } catch (const DecodeError& e) {
      if (!options.skip_damaged) throw;
      if (on_damage) on_damage(s, e);
    }
  }
  return count;
}

}  // namespace tempomesh
