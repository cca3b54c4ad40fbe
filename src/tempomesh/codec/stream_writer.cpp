#include "tempomesh/codec/stream.h"

#include "tempomesh/codec/detail/bytes.h"
#include "tempomesh/codec/detail/container.h"
#include "tempomesh/codec/inter_coder.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/geometry.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>

namespace tempomesh {

using namespace codec;

struct StreamWriter::Impl {
  Impl(const std::filesystem::path& path, const StreamWriterOptions& options);
  WrittenFrame add_key(const Mesh& key);
  WrittenFrame add_frame(const std::vector<Vec3>& positions);
  void finish();
  [[nodiscard]] std::vector<Vec3> decoded_positions() const;
  void flush_segment();
  void write(const std::vector<std::uint8_t>& bytes);
  void note_bbox(const std::vector<IVec3>& q, const Grid3& grid);

  std::filesystem::path path_;
  StagedFile staged_;  // the stream is written here and renamed onto path_ by finish()
  std::ofstream out_;
  StreamWriterOptions options_;
  double step_ = 0.0, fine_step_ = 0.0;
  std::uint64_t offset_ = 0;
  std::uint32_t frames_ = 0;
  bool finished_ = false;
  bool has_uvs_ = false;
  Vec3 bbox_min_, bbox_max_;
  // Current segment.
  KeyBlock key_;
  std::unique_ptr<InterEncoder> inter_;
  ByteWriter payload_;
  std::uint32_t segment_first_ = 0, segment_frames_ = 0;
  std::vector<std::vector<std::uint8_t>> texture_;  // the current segment's packets
  bool texture_set_ = false;
  std::uint64_t texture_bytes_ = 0;
  std::optional<SegmentSound> sound_;  // the current segment's
  std::uint64_t sound_samples_ = 0;    // of the segments written
  std::vector<SegmentInfo> segments_;
  [[nodiscard]] StreamInfo base_info() const;
};

StreamWriter::Impl::Impl(const std::filesystem::path& path, const StreamWriterOptions& options)
    : path_(path), staged_(path), options_(options) {
  if (!(options.tolerance > 0) || !std::isfinite(options.tolerance))
    throw Error("stream writer: the tolerance must be a positive number");
  if (options.uv_bits < 1 || options.uv_bits > 20) throw Error("stream writer: UV bits must be 1..20");
  // Per axis the error is at most (kQuant + 1) / 2 fine steps: half a fine
  // step when the input is put on the grid, kQuant / 2 when a residual is
  // rounded; that is tolerance / sqrt(3), so the distance is at most the tolerance.
  fine_step_ = 2.0 * options.tolerance / std::sqrt(3.0) / (kQuant + 1);
  step_ = fine_step_ * kQuant;
  if (options.texture_codec != 0) {
    if (options.texture_codec != kTextureCodecAv1 && options.texture_codec != kTextureCodecVp9)
      throw Error("stream writer: unknown texture codec " + std::to_string(options.texture_codec));
    if (options.texture_width < 2 || options.texture_height < 2 || options.texture_width > kMaxTextureSide ||
        options.texture_height > kMaxTextureSide)
      throw Error("stream writer: texture track size out of range");
  }
  if (options.chunk && options.chunk->step < 1) throw Error("stream writer: a chunk's step must be >= 1");
  if (options.sound_channels < 0 || options.sound_channels > kMaxSoundChannels)
    throw Error("stream writer: a sound track of " + std::to_string(options.sound_channels) + " channels");
  out_.open(staged_.temp(), std::ios::binary | std::ios::trunc);
  if (!out_) throw IoError(path.string() + ": cannot create the file");
  // A provisional header without an index: a reader of an unfinished file scans.
  write(header_bytes(base_info(), 0, 0));
  bbox_min_ = Vec3::Constant(std::numeric_limits<double>::infinity());
  bbox_max_ = -bbox_min_;
}

StreamInfo StreamWriter::Impl::base_info() const {
  StreamInfo info;
  info.fps = options_.fps;
  info.tolerance = options_.tolerance;
  info.units = options_.units;
  info.texture.codec = options_.texture_codec;
  info.texture.width = options_.texture_width;
  info.texture.height = options_.texture_height;
  info.chunk = options_.chunk;
  if (options_.sound_channels > 0) {
    info.sound.codec = kSoundCodecOpus;
    info.sound.channels = options_.sound_channels;
    info.sound.rate = kSoundRate;
  }
  return info;
}

void StreamWriter::Impl::write(const std::vector<std::uint8_t>& bytes) {
  out_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out_) throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
  offset_ += bytes.size();
}

void StreamWriter::Impl::note_bbox(const std::vector<IVec3>& q, const Grid3& grid) {
  for (const IVec3& p : q) {
    const Vec3 x = grid.point(p);
    bbox_min_ = bbox_min_.cwiseMin(x);
    bbox_max_ = bbox_max_.cwiseMax(x);
  }
}

namespace {

/// `texture` (a path as the caller names it) relative to `folder`; its file name alone when it
/// lies outside that folder.
std::string texture_reference(const std::string& texture, const std::filesystem::path& folder) {
  if (texture.empty()) return texture;
  std::error_code ec;
  const std::filesystem::path tex = std::filesystem::absolute(texture, ec).lexically_normal();
  std::filesystem::path dir = std::filesystem::absolute(folder, ec).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();  // "pkg/": the folder itself
  std::filesystem::path rel = tex.lexically_relative(dir);
  if (ec || rel.empty() || *rel.begin() == "..") rel = tex.filename();
  return rel.generic_string();
}

}  // namespace

WrittenFrame StreamWriter::Impl::add_key(const Mesh& key) {
  if (finished_) throw Error("stream writer: already finished");
  flush_segment();
  validate(key, "key frame " + std::to_string(frames_));
  // The grid's origin: the key's lowest corner, rounded to the step, so that
  // the grid is one lattice for the whole stream.
  Grid3 grid;
  grid.step = fine_step_;
  Vec3 lo = key.positions[0];
  for (const Vec3& p : key.positions) lo = lo.cwiseMin(p);
  for (int a = 0; a < 3; ++a) grid.origin[a] = std::floor(lo[a] / step_) * step_;
  // Motion lattice: about kLatticeCells cells along the diagonal (a power of two in grid units).
  const double cells = bounding_box(key).diagonal() / fine_step_ / kLatticeCells;
  const auto shift =
      static_cast<std::uint32_t>(std::clamp(std::lround(std::log2(std::max(cells, 2.0))), 1L, 20L));
  KeyParameters coding;
  coding.quant = kQuant;
  coding.residual_step = kQuant / 2;  // corrections land well inside the tolerance
  coding.lattice_shift = shift;
  coding.uv_bits = options_.uv_bits;
  // The texture is named relative to the stream's folder (FORMAT.md): a
  // decoder resolves it there and refuses absolute or ".." references.
  for (const std::string* name : {&key.texture_path, &key.material_name})
    for (const char c : *name)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
        throw Error("key frame " + std::to_string(frames_) +
                    ": the texture or material name holds a control character");
  std::error_code ec;
  const std::filesystem::path folder = options_.texture_folder.empty()
                                           ? std::filesystem::absolute(path_, ec).parent_path()
                                           : options_.texture_folder;
  const std::string reference = texture_reference(key.texture_path, folder);
  if (reference == key.texture_path) {
    key_ = encode_key(key, grid, coding);
  } else {
    Mesh named = key;
    named.texture_path = reference;
    key_ = encode_key(named, grid, coding);
  }
  inter_ = std::make_unique<InterEncoder>(key_.decoded);
  texture_.clear();
  texture_set_ = false;
  sound_.reset();
  inter_->set_dead_zone(kQuant / 2);
  has_uvs_ = has_uvs_ || !key_.decoded.uv_faces.empty();
  payload_ = ByteWriter{};
  payload_.u32(static_cast<std::uint32_t>(key_.bytes.size()));
  payload_.bytes(key_.bytes);
  segment_first_ = frames_;
  segment_frames_ = 1;
  note_bbox(key_.decoded.positions, grid);
  WrittenFrame f;
  f.frame = frames_++;
  f.key = true;
  f.bytes = key_.bytes.size() + 4;
  f.vertices = f.residual_vertices = key_.decoded.positions.size();
  f.faces = f.residual_faces = key_.decoded.faces.size();
  return f;
}

WrittenFrame StreamWriter::Impl::add_frame(const std::vector<Vec3>& positions) {
  if (finished_) throw Error("stream writer: already finished");
  if (!inter_) throw Error("stream writer: a frame before the first key frame");
  std::vector<IVec3> q;
  q.reserve(key_.order.size());
  for (std::uint32_t v : key_.order) {
    if (v >= positions.size()) throw Error("stream writer: fewer positions than the key frame has vertices");
    if (!positions[v].allFinite())
      throw MeshError("frame " + std::to_string(frames_) + ": vertex " + std::to_string(v) +
                      " is not finite");
    q.push_back(key_.decoded.grid.quantize(positions[v]));
  }
  InterStats stats;
  const std::vector<std::uint8_t> block = inter_->encode(q, &stats);
  payload_.u32(static_cast<std::uint32_t>(block.size()));
  payload_.bytes(block);
  ++segment_frames_;
  note_bbox(q, key_.decoded.grid);
  WrittenFrame f;
  f.frame = frames_++;
  f.bytes = block.size() + 4;
  f.vertices = q.size();
  f.faces = key_.decoded.faces.size();
  f.residual_vertices = stats.residual_vertices;
  f.residual_faces = stats.residual_faces;
  f.predictor = stats.predictor;
  return f;
}

void StreamWriter::set_texture(std::vector<std::vector<std::uint8_t>> packets) {
  if (impl_->options_.texture_codec == 0) throw Error("stream writer: the stream has no texture track");
  if (!impl_->inter_) throw Error("stream writer: a texture before the first key frame");
  impl_->texture_ = std::move(packets);
  impl_->texture_set_ = true;
}

void StreamWriter::set_sound(SegmentSound sound) {
  const Impl& w = *impl_;
  if (w.options_.sound_channels == 0) throw Error("stream writer: the stream has no sound track");
  if (!w.inter_) throw Error("stream writer: a sound before the first key frame");
  if (sound.channels != w.options_.sound_channels)
    throw Error("stream writer: a segment's sound has " + std::to_string(sound.channels) +
                " channels, the track " + std::to_string(w.options_.sound_channels));
  if (sound.first_sample != w.sound_samples_)
    throw Error("stream writer: segment " + std::to_string(w.segments_.size()) +
                "'s sound starts at sample " + std::to_string(sound.first_sample) +
                ", the previous one ended at " + std::to_string(w.sound_samples_));
  impl_->sound_ = std::move(sound);
}

Mesh StreamWriter::decoded_mesh() const {
  if (!impl_->inter_) return {};
  return to_mesh(impl_->key_.decoded, impl_->inter_->current());
}

std::vector<Vec3> StreamWriter::Impl::decoded_positions() const {
  std::vector<Vec3> out;
  if (!inter_) return out;
  std::uint32_t n = 0;
  for (std::uint32_t v : key_.order) n = std::max(n, v + 1);
  out.assign(n, Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  const auto& cur = inter_->current();
  for (std::size_t i = 0; i < key_.order.size(); ++i) out[key_.order[i]] = key_.decoded.grid.point(cur[i]);
  return out;
}

void StreamWriter::Impl::flush_segment() {
  if (!inter_) return;
  std::uint32_t texture_offset = 0;
  if (options_.texture_codec != 0) {
    if (!texture_set_ || texture_.size() != segment_frames_)
      throw Error("stream writer: segment " + std::to_string(segments_.size()) + " (" +
                  frames_text(segment_first_, segment_frames_) +
                  ") needs one texture packet per frame, has " + std::to_string(texture_.size()));
    const std::vector<std::uint8_t> t = texture_block_bytes(options_.texture_codec, options_.texture_width,
                                                            options_.texture_height, texture_);
    if (payload_.size() + 4 + t.size() > kMaxPayload)
      throw Error("stream writer: segment too large for the format");
    payload_.u32(static_cast<std::uint32_t>(t.size()));
    texture_offset = static_cast<std::uint32_t>(kSegmentHeaderSize + payload_.size());
    payload_.bytes(t);
    texture_bytes_ += t.size();
    texture_.clear();
    texture_set_ = false;
  }
  if (payload_.size() > kMaxPayload) throw Error("stream writer: segment too large for the format");
  SegmentHeader h;
  h.index = static_cast<std::uint32_t>(segments_.size());
  h.first_frame = segment_first_;
  h.frames = segment_frames_;
  h.payload = static_cast<std::uint32_t>(payload_.size());
  h.crc = crc32(payload_.data().data(), payload_.size());
  SegmentInfo s;
  s.offset = offset_;
  s.bytes = static_cast<std::uint32_t>(kSegmentHeaderSize + payload_.size());
  s.first_frame = segment_first_;
  s.frames = segment_frames_;
  s.vertices = static_cast<std::uint32_t>(key_.decoded.positions.size());
  s.faces = static_cast<std::uint32_t>(key_.decoded.faces.size());
  s.texture_offset = texture_offset;
  write(segment_header_bytes(h));
  write(payload_.data());
  if (options_.sound_channels != 0) {
    // 1.3: the segment's sound block follows it, outside the segment (older readers skip it).
    if (!sound_)
      throw Error("stream writer: segment " + std::to_string(segments_.size()) + " (" +
                  frames_text(segment_first_, segment_frames_) + ") needs its sound");
    const std::vector<std::uint8_t> block = sound_block_bytes(*sound_, h.index, h.first_frame, h.frames);
    s.sound_bytes = static_cast<std::uint32_t>(block.size());
    s.sound_first_sample = sound_->first_sample;
    s.sound_samples = sound_->samples;
    sound_samples_ += sound_->samples;
    write(block);
    sound_.reset();
  }
  segments_.push_back(s);
  inter_.reset();
  payload_ = ByteWriter{};
}

void StreamWriter::Impl::finish() {
  if (finished_) return;
  flush_segment();
  const std::vector<std::uint8_t> index = index_bytes(segments_, options_.texture_codec != 0);
  if (options_.chunk) write(chunk_record_bytes(*options_.chunk));  // 1.2: just before the index
  const std::uint64_t index_offset = offset_;
  const auto index_size = static_cast<std::uint32_t>(index.size());
  write(index);
  StreamInfo info = base_info();
  info.has_uvs = has_uvs_;
  info.frames = frames_;
  info.segments = static_cast<std::uint32_t>(segments_.size());
  if (frames_ > 0) {
    info.bbox_min = bbox_min_;
    info.bbox_max = bbox_max_;
  }
  out_.seekp(0);
  const std::vector<std::uint8_t> header = header_bytes(info, index_offset, index_size);
  out_.write(reinterpret_cast<const char*>(header.data()), static_cast<std::streamsize>(header.size()));
  out_.flush();
  if (!out_) throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
  out_.close();
  if (!out_) throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
  staged_.commit();
  finished_ = true;
}

StreamWriter::StreamWriter(const std::filesystem::path& path, const StreamWriterOptions& options)
    : impl_(std::make_unique<Impl>(path, options)) {}
StreamWriter::~StreamWriter() = default;
WrittenFrame StreamWriter::add_key(const Mesh& key) { return impl_->add_key(key); }
WrittenFrame StreamWriter::add_frame(const std::vector<Vec3>& positions) {
  return impl_->add_frame(positions);
}
void StreamWriter::finish() { impl_->finish(); }
std::vector<Vec3> StreamWriter::decoded_positions() const { return impl_->decoded_positions(); }
double StreamWriter::step() const { return impl_->step_; }
const std::vector<std::uint32_t>& StreamWriter::vertex_order() const { return impl_->key_.order; }
std::uint64_t StreamWriter::bytes_written() const { return impl_->offset_; }

}  // namespace tempomesh
