#include "tempomesh/codec/stream.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>

#include "tempomesh/core/geometry.h"

namespace tempomesh {
namespace {

using codec::ByteReader;
using codec::ByteWriter;

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'T', 'M', 'V', 0x0D, 0x0A, 0x1A, 0x0A};
constexpr std::size_t kHeaderSize = 112;
constexpr std::uint32_t kSegmentMagic = 0x47534D54;  // "TMSG"
constexpr std::uint32_t kIndexMagic = 0x58494D54;    // "TMIX"
constexpr std::size_t kSegmentHeaderSize = 28;
constexpr std::size_t kIndexEntrySize = 28;
constexpr std::uint32_t kFlagUvs = 1;
/// No segment payload is larger (a key frame of kMaxFaces faces codes to far less).
constexpr std::uint32_t kMaxPayload = 1u << 30;
/// Inter-frame residual step in fine grid units.
constexpr std::uint32_t kQuant = 16;
/// Cells of the inter frames' motion lattice along the key's diagonal.
constexpr double kLatticeCells = 12.0;

std::vector<std::uint8_t> header_bytes(const StreamInfo& info, std::uint64_t index_offset,
                                       std::uint32_t index_size) {
  ByteWriter w;
  w.bytes(kMagic.data(), kMagic.size());
  w.u16(kTmvVersionMajor);
  w.u16(kTmvVersionMinor);
  w.u32(info.has_uvs ? kFlagUvs : 0);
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
  w.u32(codec::crc32(w.data().data(), w.size()));
  return w.take();
}

struct SegmentHeader {
  std::uint32_t index = 0, first_frame = 0, frames = 0, payload = 0, crc = 0;
};

std::vector<std::uint8_t> segment_header_bytes(const SegmentHeader& h) {
  ByteWriter w;
  w.u32(kSegmentMagic);
  w.u32(h.index);
  w.u32(h.first_frame);
  w.u32(h.frames);
  w.u32(h.payload);
  w.u32(h.crc);
  w.u32(codec::crc32(w.data().data(), w.size()));
  return w.take();
}

/// Parses a segment header; false when its magic or checksum is wrong.
bool parse_segment_header(const std::uint8_t* p, SegmentHeader& h) {
  ByteReader r(p, kSegmentHeaderSize, "segment header");
  if (r.u32() != kSegmentMagic) return false;
  h.index = r.u32();
  h.first_frame = r.u32();
  h.frames = r.u32();
  h.payload = r.u32();
  h.crc = r.u32();
  return r.u32() == codec::crc32(p, kSegmentHeaderSize - 4);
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

}  // namespace

// ---------------------------------------------------------------------------
// Writer

StreamWriter::StreamWriter(const std::filesystem::path& path, const StreamWriterOptions& options)
    : path_(path), options_(options) {
  if (!(options.tolerance > 0) || !std::isfinite(options.tolerance))
    throw Error("stream writer: the tolerance must be a positive number");
  if (options.uv_bits < 1 || options.uv_bits > 20) throw Error("stream writer: UV bits must be 1..20");
  // Per axis the error is at most (kQuant + 1) / 2 fine steps: half a fine
  // step when the input is put on the grid, kQuant / 2 when a residual is
  // rounded; that is tolerance / sqrt(3), so the distance is at most the tolerance.
  fine_step_ = 2.0 * options.tolerance / std::sqrt(3.0) / (kQuant + 1);
  step_ = fine_step_ * kQuant;
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw IoError(path.string() + ": cannot create the file");
  // A provisional header without an index: a reader of an unfinished file scans.
  StreamInfo info;
  info.fps = options_.fps;
  info.tolerance = options_.tolerance;
  info.units = options_.units;
  write(header_bytes(info, 0, 0));
  bbox_min_ = Vec3::Constant(std::numeric_limits<double>::infinity());
  bbox_max_ = -bbox_min_;
}

StreamWriter::~StreamWriter() = default;

void StreamWriter::write(const std::vector<std::uint8_t>& bytes) {
  out_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out_) throw IoError(path_.string() + ": write failed");
  offset_ += bytes.size();
}

void StreamWriter::note_bbox(const std::vector<codec::IVec3>& q, const codec::Grid3& grid) {
  for (const codec::IVec3& p : q) {
    const Vec3 x = grid.point(p);
    bbox_min_ = bbox_min_.cwiseMin(x);
    bbox_max_ = bbox_max_.cwiseMax(x);
  }
}

CodedFrame StreamWriter::add_key(const Mesh& key) {
  if (finished_) throw Error("stream writer: already finished");
  flush_segment();
  validate(key, "key frame " + std::to_string(frames_));
  // The grid's origin: the key's lowest corner, rounded to the step, so that
  // the grid is one lattice for the whole stream.
  codec::Grid3 grid;
  grid.step = fine_step_;
  Vec3 lo = key.positions[0];
  for (const Vec3& p : key.positions) lo = lo.cwiseMin(p);
  for (int a = 0; a < 3; ++a) grid.origin[a] = std::floor(lo[a] / step_) * step_;
  // Motion lattice: about kLatticeCells cells along the diagonal (a power of two in grid units).
  const double cells = bounding_box(key).diagonal() / fine_step_ / kLatticeCells;
  const auto shift =
      static_cast<std::uint32_t>(std::clamp(std::lround(std::log2(std::max(cells, 2.0))), 1L, 20L));
  codec::KeyCoding coding;
  coding.quant = kQuant;
  coding.residual_step = kQuant / 2;  // corrections land well inside the tolerance
  coding.lattice_shift = shift;
  coding.uv_bits = options_.uv_bits;
  key_ = codec::encode_key(key, grid, coding);
  inter_ = std::make_unique<codec::InterCoder>(key_.decoded);
  inter_->set_dead_zone(kQuant / 2);
  has_uvs_ = has_uvs_ || !key_.decoded.uv_faces.empty();
  payload_ = ByteWriter{};
  payload_.u32(static_cast<std::uint32_t>(key_.bytes.size()));
  payload_.bytes(key_.bytes);
  segment_first_ = frames_;
  segment_frames_ = 1;
  note_bbox(key_.decoded.positions, grid);
  CodedFrame f;
  f.frame = frames_++;
  f.key = true;
  f.bytes = key_.bytes.size() + 4;
  f.vertices = f.residual_vertices = key_.decoded.positions.size();
  f.faces = f.residual_faces = key_.decoded.faces.size();
  return f;
}

CodedFrame StreamWriter::add_frame(const std::vector<Vec3>& positions) {
  if (finished_) throw Error("stream writer: already finished");
  if (!inter_) throw Error("stream writer: a frame before the first key frame");
  std::vector<codec::IVec3> q;
  q.reserve(key_.order.size());
  for (std::uint32_t v : key_.order) {
    if (v >= positions.size()) throw Error("stream writer: fewer positions than the key frame has vertices");
    if (!positions[v].allFinite())
      throw MeshError("frame " + std::to_string(frames_) + ": vertex " + std::to_string(v) +
                      " is not finite");
    q.push_back(key_.decoded.grid.quantize(positions[v]));
  }
  codec::InterStats stats;
  const std::vector<std::uint8_t> block = inter_->encode(q, &stats);
  payload_.u32(static_cast<std::uint32_t>(block.size()));
  payload_.bytes(block);
  ++segment_frames_;
  note_bbox(q, key_.decoded.grid);
  CodedFrame f;
  f.frame = frames_++;
  f.bytes = block.size() + 4;
  f.vertices = q.size();
  f.faces = key_.decoded.faces.size();
  f.residual_vertices = stats.residual_vertices;
  f.residual_faces = stats.residual_faces;
  f.mode = stats.mode;
  return f;
}

std::vector<Vec3> StreamWriter::decoded_positions() const {
  std::vector<Vec3> out;
  if (!inter_) return out;
  std::uint32_t n = 0;
  for (std::uint32_t v : key_.order) n = std::max(n, v + 1);
  out.assign(n, Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  const auto& cur = inter_->current();
  for (std::size_t i = 0; i < key_.order.size(); ++i) out[key_.order[i]] = key_.decoded.grid.point(cur[i]);
  return out;
}

void StreamWriter::flush_segment() {
  if (!inter_) return;
  if (payload_.size() > kMaxPayload) throw Error("stream writer: segment too large for the format");
  SegmentHeader h;
  h.index = static_cast<std::uint32_t>(segments_.size());
  h.first_frame = segment_first_;
  h.frames = segment_frames_;
  h.payload = static_cast<std::uint32_t>(payload_.size());
  h.crc = codec::crc32(payload_.data().data(), payload_.size());
  SegmentInfo s;
  s.offset = offset_;
  s.bytes = static_cast<std::uint32_t>(kSegmentHeaderSize + payload_.size());
  s.first_frame = segment_first_;
  s.frames = segment_frames_;
  s.vertices = static_cast<std::uint32_t>(key_.decoded.positions.size());
  s.faces = static_cast<std::uint32_t>(key_.decoded.faces.size());
  write(segment_header_bytes(h));
  write(payload_.data());
  segments_.push_back(s);
  inter_.reset();
  payload_ = ByteWriter{};
}

void StreamWriter::finish() {
  if (finished_) return;
  flush_segment();
  ByteWriter w;
  w.u32(kIndexMagic);
  w.u32(static_cast<std::uint32_t>(segments_.size()));
  for (const SegmentInfo& s : segments_) {
    w.u64(s.offset);
    w.u32(s.bytes);
    w.u32(s.first_frame);
    w.u32(s.frames);
    w.u32(s.vertices);
    w.u32(s.faces);
  }
  w.u32(codec::crc32(w.data().data(), w.size()));
  const std::uint64_t index_offset = offset_;
  const auto index_size = static_cast<std::uint32_t>(w.size());
  write(w.data());
  StreamInfo info;
  info.has_uvs = has_uvs_;
  info.frames = frames_;
  info.segments = static_cast<std::uint32_t>(segments_.size());
  info.fps = options_.fps;
  info.tolerance = options_.tolerance;
  if (frames_ > 0) {
    info.bbox_min = bbox_min_;
    info.bbox_max = bbox_max_;
  }
  info.units = options_.units;
  out_.seekp(0);
  const std::vector<std::uint8_t> header = header_bytes(info, index_offset, index_size);
  out_.write(reinterpret_cast<const char*>(header.data()), static_cast<std::streamsize>(header.size()));
  out_.flush();
  if (!out_) throw IoError(path_.string() + ": write failed");
  out_.close();
  finished_ = true;
}

// ---------------------------------------------------------------------------
// Reader

StreamReader StreamReader::open(const std::filesystem::path& path) {
  StreamReader r;
  r.name_ = path.string();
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
  if (!std::equal(kMagic.begin(), kMagic.end(), head.begin()))
    throw DecodeError(name_ + ": not a .tmv stream (bad magic)");
  ByteReader r(head.data(), head.size(), name_ + ": header");
  r.view(kMagic.size());
  info_.version_major = r.u16();
  info_.version_minor = r.u16();
  if (info_.version_major != kTmvVersionMajor)
    throw DecodeError(name_ + ": unsupported format version " + std::to_string(info_.version_major) + "." +
                      std::to_string(info_.version_minor) + " (this decoder reads " +
                      std::to_string(kTmvVersionMajor) + ".x)");
  const std::uint32_t flags = r.u32();
  info_.has_uvs = (flags & kFlagUvs) != 0;
  if ((flags & ~kFlagUvs) != 0)  // reserved bits must be zero (a later minor version may use them)
    throw DecodeError(name_ + ": reserved header flags set (0x" + hex32(flags & ~kFlagUvs) +
                      "): damaged, or written by a newer encoder");
  info_.frames = r.u32();
  info_.segments = r.u32();
  info_.fps = r.f64();
  info_.tolerance = r.f64();
  for (int a = 0; a < 3; ++a) info_.bbox_min[a] = r.f64();
  for (int a = 0; a < 3; ++a) info_.bbox_max[a] = r.f64();
  const std::uint64_t index_offset = r.u64();
  const std::uint32_t index_size = r.u32();
  const std::uint8_t* units = r.view(8);
  info_.units.assign(reinterpret_cast<const char*>(units), strnlen(reinterpret_cast<const char*>(units), 8));
  const std::uint32_t crc = r.u32();
  if (crc != codec::crc32(head.data(), kHeaderSize - 4))
    throw DecodeError(name_ + ": header damaged (checksum mismatch)");

  // The index, when the header points to one that is whole.
  bool indexed = false;
  if (index_offset >= kHeaderSize && index_size >= 12 && index_offset <= size_ &&
      index_size <= size_ - index_offset && (index_size - 12) % kIndexEntrySize == 0) {
    const std::vector<std::uint8_t> index = read(index_offset, index_size, "index");
    ByteReader x(index.data(), index.size(), name_ + ": index");
    const std::uint32_t magic = x.u32(), count = x.u32();
    const bool whole = magic == kIndexMagic && count == (index_size - 12) / kIndexEntrySize &&
                       codec::crc32(index.data(), index.size() - 4) ==
                           ByteReader(index.data() + index.size() - 4, 4, "index").u32();
    if (whole) {
      std::uint64_t next_frame = 0;
      segments_.reserve(count);
      for (std::uint32_t i = 0; i < count; ++i) {
        SegmentInfo s;
        s.offset = x.u64();
        s.bytes = x.u32();
        s.first_frame = x.u32();
        s.frames = x.u32();
        s.vertices = x.u32();
        s.faces = x.u32();
        if (s.first_frame != next_frame || s.frames == 0 || s.offset > size_ || s.bytes > size_ - s.offset) {
          segments_.clear();
          break;
        }
        next_frame += s.frames;
        segments_.push_back(s);
      }
      indexed = segments_.size() == count && next_frame == info_.frames && count == info_.segments;
    }
  }
  if (!indexed) {
    segments_.clear();
    scan();
  }
  info_.indexed = indexed;
}

void StreamReader::scan() {
  // Walk the segments from the header on; after a damaged header, look for the
  // next segment magic whose header checksum holds.
  std::uint64_t pos = kHeaderSize;
  std::uint32_t frames = 0;
  constexpr std::uint64_t kChunk = 1 << 16;
  while (pos + kSegmentHeaderSize <= size_) {
    const std::vector<std::uint8_t> h = read(pos, kSegmentHeaderSize, "segment header");
    SegmentHeader sh;
    if (parse_segment_header(h.data(), sh) && sh.payload <= size_ - pos - kSegmentHeaderSize) {
      SegmentInfo s;
      s.offset = pos;
      s.bytes = static_cast<std::uint32_t>(kSegmentHeaderSize + sh.payload);
      s.first_frame = sh.first_frame;
      s.frames = sh.frames;
      // Key counts: the first bytes of the key block.
      if (sh.payload >= 16) {
        const std::vector<std::uint8_t> k = read(pos + kSegmentHeaderSize + 4, 8, "key header");
        ByteReader kr(k.data(), k.size(), "key header");
        s.vertices = kr.u32();
        s.faces = kr.u32();
      }
      segments_.push_back(s);
      frames = std::max(frames, sh.first_frame + sh.frames);
      pos += s.bytes;
      continue;
    }
    if (parse_segment_header(h.data(), sh)) {  // a whole header whose payload was cut off
      SegmentInfo s;
      s.offset = pos;
      s.bytes =
          static_cast<std::uint32_t>(std::min<std::uint64_t>(kSegmentHeaderSize + sh.payload, size_ - pos));
      s.first_frame = sh.first_frame;
      s.frames = sh.frames;
      segments_.push_back(s);  // decoding it reports the truncation
      frames = std::max(frames, sh.first_frame + sh.frames);
      break;
    }
    // Resynchronise: the next occurrence of the magic.
    bool found = false;
    for (std::uint64_t at = pos + 1; at + kSegmentHeaderSize <= size_ && !found; at += kChunk) {
      const std::uint64_t n = std::min<std::uint64_t>(kChunk + 3, size_ - at);
      const std::vector<std::uint8_t> buf = read(at, n, "scan");
      for (std::size_t i = 0; i + 4 <= buf.size(); ++i)
        if (buf[i] == 'T' && buf[i + 1] == 'M' && buf[i + 2] == 'S' && buf[i + 3] == 'G') {
          pos = at + i;
          found = true;
          break;
        }
    }
    if (!found) break;
  }
  if (info_.frames == 0) info_.frames = frames;
  info_.segments = static_cast<std::uint32_t>(segments_.size());
}

void StreamReader::decode_segment_grid(std::size_t i, const GridSink& sink, std::size_t first,
                                       std::size_t last) const {
  if (i >= segments_.size()) throw DecodeError(name_ + ": no segment " + std::to_string(i));
  const SegmentInfo& s = segments_[i];
  const std::string what =
      name_ + ": segment " + std::to_string(i) + " (" + frames_text(s.first_frame, s.frames) + ")";
  if (s.bytes < kSegmentHeaderSize) throw DecodeError(what + ": truncated");
  const std::vector<std::uint8_t> hb = read(s.offset, kSegmentHeaderSize, "segment " + std::to_string(i));
  SegmentHeader h;
  if (!parse_segment_header(hb.data(), h)) throw DecodeError(what + ": segment header damaged");
  if (h.first_frame != s.first_frame || h.frames != s.frames)
    throw DecodeError(what + ": header disagrees with the index");
  if (h.payload > kMaxPayload || h.payload > size_ - s.offset - kSegmentHeaderSize)
    throw DecodeError(what + ": truncated (payload of " + std::to_string(h.payload) + " bytes, " +
                      std::to_string(size_ - s.offset - kSegmentHeaderSize) + " left in the file)");
  const std::vector<std::uint8_t> payload = read(s.offset + kSegmentHeaderSize, h.payload, what);
  if (codec::crc32(payload.data(), payload.size()) != h.crc)
    throw DecodeError(what + ": checksum mismatch (damaged)");
  if (h.frames == 0 || h.frames > payload.size() / 4)
    throw DecodeError(what + ": frame count exceeds the payload");

  ByteReader r(payload.data(), payload.size(), what);
  const std::uint32_t key_size = r.u32();
  const std::uint8_t* key_data = r.view(key_size);
  const codec::KeyFrame key =
      codec::decode_key(key_data, key_size, what + ", key frame " + std::to_string(h.first_frame));
  const std::size_t f0 = h.first_frame;
  if (f0 >= first && f0 <= last) sink(f0, key, key.positions);
  std::optional<codec::InterCoder> inter;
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
    const std::vector<codec::IVec3>& q = inter->decode(r.view(size), size, fwhat);
    if (frame >= first) sink(frame, key, q);
  }
  if (r.left() != 0)
    throw DecodeError(what + ": " + std::to_string(r.left()) + " unexpected bytes after the last frame");
}

void StreamReader::decode_segment(std::size_t i, const std::function<void(std::size_t, const Mesh&)>& sink,
                                  std::size_t first, std::size_t last) const {
  Mesh mesh;
  decode_segment_grid(
      i,
      [&](std::size_t frame, const codec::KeyFrame& key, const std::vector<codec::IVec3>& positions) {
        if (mesh.faces.empty()) {
          mesh = codec::to_mesh(key, positions);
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
