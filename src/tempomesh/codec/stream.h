// The .tmv container (docs/FORMAT.md): a fixed header, one segment per key
// frame group (the key frame and the inter frames that follow it, with a
// checksum), and an index of the segments for random access. The writer
// streams segments out as they complete; the reader decodes any segment on
// its own and, when the index is lost (a truncated file), finds the segments
// by scanning.
#pragma once

#include "tempomesh/codec/key_coder.h"
#include "tempomesh/codec/texture_codec.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tempomesh {

/// The format's version, kept apart from the library's (docs/FORMAT.md).
inline constexpr std::uint16_t kTmvVersionMajor = 1;
/// The newest minor version: 1.1 adds the texture track, 1.2 the chunk
/// record. A stream without either is written as 1.0, byte for byte what a
/// 1.0 encoder writes; one without a chunk record as 1.1 or 1.0.
inline constexpr std::uint16_t kTmvVersionMinor = 2;

/// Largest texture track picture side the format takes (texels).
inline constexpr int kMaxTextureSide = 8192;

/// A stream's texture track: every frame's texture in its key frame's UV
/// layout, coded as video, one closed group of pictures per segment.
struct TextureTrackInfo {
  std::uint32_t codec = 0;  ///< 0: no track; kTextureCodecAv1, kTextureCodecVp9.
  int width = 0, height = 0;
  std::uint64_t bytes = 0;  ///< Of the texture blocks of all segments (0 when the index was lost).
};

/// One segment's texture: one packet per frame, the first a key frame.
struct SegmentTexture {
  std::uint32_t codec = 0;
  int width = 0, height = 0;
  std::vector<std::vector<std::uint8_t>> packets;
};

/// Version 1.2's chunk record (docs/FORMAT.md, "Chunk record"): which frames
/// of the input a stream encoded from part of it holds, so that chunks encoded
/// apart (`tempomesh encode --frames`, one per cluster task) can be joined
/// (`concat_streams`) and checked for gaps and overlaps.
struct ChunkInfo {
  std::uint32_t first = 0;         ///< The input frame that the stream's frame 0 is.
  std::uint32_t step = 1;          ///< Input frames from one frame to the next (`--every`).
  std::uint32_t input_frames = 0;  ///< Frames of the whole input.
  /// The input frame that a stream of `frames` frames ends with.
  [[nodiscard]] std::uint64_t last_input_frame(std::uint32_t frames) const {
    return std::uint64_t{first} + std::uint64_t{step} * (frames > 0 ? frames - 1 : 0);
  }
  friend bool operator==(const ChunkInfo&, const ChunkInfo&) = default;
};

/// What the header of a stream says.
struct StreamInfo {
  int version_major = kTmvVersionMajor, version_minor = kTmvVersionMinor;
  bool has_uvs = false;
  std::uint32_t frames = 0;
  std::uint32_t segments = 0;
  double fps = 30.0;
  double tolerance = 0.0;  ///< Largest distance of a decoded vertex from the encoder's input.
  Vec3 bbox_min = Vec3::Zero(), bbox_max = Vec3::Zero();
  std::string units;  ///< "mm", "m", ... or empty.
  bool indexed =
      true;  ///< False when the index was missing or damaged and the segments were found by scanning.
  TextureTrackInfo texture;  ///< Version 1.1: the texture track (codec 0: none).
  /// Version 1.2: the chunk record, when the stream has one (read only from an
  /// indexed stream: it lies before the index).
  std::optional<ChunkInfo> chunk;
  [[nodiscard]] bool has_texture() const { return texture.codec != 0; }
};

namespace codec {
struct SegmentHeader;  // detail/container.h
}  // namespace codec

/// One segment: a key frame and the inter frames that follow it.
struct SegmentInfo {
  std::uint64_t offset = 0;  ///< Of the segment header, from the start of the file.
  std::uint32_t bytes = 0;   ///< Header and payload.
  std::uint32_t first_frame = 0;
  std::uint32_t frames = 0;
  std::uint32_t vertices = 0, faces = 0;  ///< Of the key frame.
  /// Version 1.1 with a texture track: where the segment's texture block
  /// starts, from the segment header (0: unknown, the index was lost); its
  /// size is `bytes - texture_offset`.
  std::uint32_t texture_offset = 0;
};

/// Options for `StreamWriter`.
struct StreamWriterOptions {
  /// Largest distance of a decoded vertex from the position given to the
  /// writer, in the sequence's units; must be > 0. Residuals are rounded to a
  /// step of 2 tolerance / sqrt(3) * 16/17 per axis, on a grid 16 times finer.
  double tolerance = 0.0;
  int uv_bits = 12;  ///< UV quantization over the UVs' range, bits (1..20; Draco's default 12).
  double fps = 30.0;
  std::string units;  ///< Written to the header (at most 8 characters).
  /// A texture track (format 1.1): the codec id and picture size; every
  /// segment then needs `StreamWriter::set_texture`. Codec 0: none (format 1.0).
  std::uint32_t texture_codec = 0;
  int texture_width = 0, texture_height = 0;
  /// A chunk record (format 1.2): the frames are part of a longer input.
  std::optional<ChunkInfo> chunk;
  /// The folder that key frames name their texture file relative to (its bare name when it
  /// lies outside): where a reader will look, the stream's own (empty, the default) or a
  /// package's for a stream that is cut into one.
  std::filesystem::path texture_folder;
};

/// What the writer did with one frame.
struct WrittenFrame {
  std::size_t frame = 0;
  bool key = false;
  std::size_t bytes = 0;  ///< Of the frame's block in the stream.
  std::size_t vertices = 0, faces = 0;
  std::size_t residual_vertices = 0;  ///< Key: every vertex; inter: those whose prediction needed correcting.
  std::size_t residual_faces = 0;     ///< Key: every face; inter: faces with a corrected vertex.
  int predictor = 0;                  ///< Inter frames: the predictor chosen (codec/inter_coder.h).
};

/// Writes a .tmv stream frame by frame; only the current segment is held.
class StreamWriter {
 public:
  /// Writes to a new temporary file beside `path` (core/files.h's StagedFile)
  /// that `finish()` renames onto `path`; a writer destroyed unfinished removes
  /// it, so an existing file at `path` is only ever replaced by a whole stream.
  /// Throws IoError when the temporary cannot be created.
  StreamWriter(const std::filesystem::path& path, const StreamWriterOptions& options);
  ~StreamWriter();
  StreamWriter(const StreamWriter&) = delete;
  StreamWriter& operator=(const StreamWriter&) = delete;

  /// Starts a segment with this key frame (connectivity, UVs, texture reference).
  WrittenFrame add_key(const Mesh& key);
  /// The next frame of the current segment: the key's vertices at these
  /// positions (indexed as the key mesh given to `add_key`).
  WrittenFrame add_frame(const std::vector<Vec3>& positions);
  /// The current segment's texture: one packet per frame (given before the
  /// next `add_key` or `finish`, which throw without it when the track is on).
  void set_texture(std::vector<std::vector<std::uint8_t>> packets);
  /// Writes the last segment, the index and the final header, and moves the
  /// stream into place.
  void finish();

  /// The decoded positions of the last frame (indexed as the key mesh given to
  /// `add_key`): what a decoder will produce.
  [[nodiscard]] std::vector<Vec3> decoded_positions() const;
  /// The last frame as a decoder produces it: the segment's key connectivity
  /// and UVs (decoded, in the decoder's vertex order) at the last frame's positions.
  [[nodiscard]] Mesh decoded_mesh() const;
  /// The residual step (per axis; a decoded vertex is within half of it, plus
  /// half a fine step, of its input).
  [[nodiscard]] double step() const;
  /// The decoder's vertex order of the current segment: entry i is the index,
  /// in the key mesh given to `add_key`, of decoded vertex i.
  [[nodiscard]] const std::vector<std::uint32_t>& vertex_order() const;
  [[nodiscard]] std::uint64_t bytes_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One segment as the files of a packaged stream: `geometry`, a geometry-only
/// stream (format 1.0) of its frames alone, numbered from 0, with its own
/// header and index (any reader decodes it), and `texture`, its texture block
/// (docs/FORMAT.md, "Texture block"; empty without a texture track).
struct SegmentFiles {
  std::vector<std::uint8_t> geometry, texture;
};

/// Where a texture block's packets lie (`texture_block_layout`).
struct TextureBlockLayout {
  std::uint32_t codec = 0;
  int width = 0, height = 0;
  std::vector<std::pair<std::size_t, std::size_t>> packets;  ///< Per frame: offset in the block, bytes.
};

/// The layout of a texture block of `frames` frames, every size checked as `parse_texture_block`
/// checks it, nothing copied (a browser hands the packets to its decoder as views). Throws
/// DecodeError starting with `what` on damage.
TextureBlockLayout texture_block_layout(const std::uint8_t* data, std::size_t size, std::uint32_t first_frame,
                                        std::uint32_t frames, const std::string& what);

/// Parses a texture block (docs/FORMAT.md, "Texture block") of `frames`
/// frames, the first numbered `first_frame` in messages: a segment's, or a
/// packaged stream's texture file. Without `packets`, only its fixed part.
/// Throws DecodeError starting with `what` on damage.
SegmentTexture parse_texture_block(const std::uint8_t* data, std::size_t size, std::uint32_t first_frame,
                                   std::uint32_t frames, const std::string& what, bool packets = true);

/// Options for `StreamReader::decode`.
struct DecodeOptions {
  std::size_t first = 0;                                       ///< First frame wanted.
  std::size_t last = std::numeric_limits<std::size_t>::max();  ///< Last frame wanted (inclusive).
  bool skip_damaged = false;  ///< Report damaged segments to `on_damage` and go on, instead of throwing.
};

/// Reads a .tmv stream: header and index at once, segments on demand.
class StreamReader {
 public:
  /// Throws DecodeError naming the file on a bad magic, version or header.
  static StreamReader open(const std::filesystem::path& path);
  static StreamReader from_memory(std::vector<std::uint8_t> bytes, std::string name = "<memory>");

  [[nodiscard]] const StreamInfo& info() const { return info_; }
  [[nodiscard]] const std::vector<SegmentInfo>& segments() const { return segments_; }
  [[nodiscard]] const std::string& name() const { return name_; }

  /// Decodes segment `i`: calls `sink(frame, mesh)` for each of its frames in
  /// [first, last] (the mesh is reused between calls). Throws DecodeError
  /// naming the file, segment and frame on damage.
  void decode_segment(std::size_t i, const std::function<void(std::size_t, const Mesh&)>& sink,
                      std::size_t first = 0,
                      std::size_t last = std::numeric_limits<std::size_t>::max()) const;

  /// What `decode_segment_grid` passes per frame: the frame number, the
  /// segment's key (connectivity, UVs, grids) and the frame's grid positions
  /// in the key's coded vertex order (valid during the call).
  using GridSink =
      std::function<void(std::size_t, const codec::QuantizedKey&, const std::vector<codec::IVec3>&)>;
  /// Decodes segment `i` without converting to a `Mesh`: the exact integer
  /// values every decoder of the format reproduces bit for bit.
  void decode_segment_grid(std::size_t i, const GridSink& sink, std::size_t first = 0,
                           std::size_t last = std::numeric_limits<std::size_t>::max()) const;

  /// The texture reference of segment `i`'s key frame as the stream holds it (relative to the
  /// stream's folder; empty: none): the segment's header and the key block's first bytes are
  /// read (at most 64 KiB, not checksummed: decoding the segment checks it), nothing is
  /// decoded. Throws DecodeError on a damaged header or reference.
  [[nodiscard]] std::string key_texture(std::size_t i) const;
  /// Where a key frame's texture reference points: resolved against the folder of the stream
  /// file (FORMAT.md); a stream read from memory gives the reference as it is.
  [[nodiscard]] std::string resolve_texture(const std::string& reference) const;
  /// The texture packets of segment `i` (format 1.1 with a texture track; the
  /// video itself is decoded by video/video.h). Throws DecodeError naming the
  /// file and segment on damage, or when the stream has no texture track.
  [[nodiscard]] SegmentTexture segment_texture(std::size_t i) const;

  /// Segment `i` as the files of a packaged stream (`SegmentFiles`); the
  /// geometry stream's header carries `bbox_min`/`bbox_max` (the segment's
  /// frames' box, which the caller measures). Byte for byte the segment's
  /// geometry blocks: nothing is decoded or coded again. Throws DecodeError
  /// naming the file and segment on damage.
  [[nodiscard]] SegmentFiles segment_files(std::size_t i, const Vec3& bbox_min, const Vec3& bbox_max) const;
  /// Segment `i` as the stream holds it, header and payload, both checksums
  /// checked (nothing is decoded). Throws DecodeError naming the file and segment on damage.
  [[nodiscard]] std::vector<std::uint8_t> segment_bytes(std::size_t i) const;

  /// Decodes the segments that hold frames in [options.first, options.last].
  /// With `skip_damaged`, a damaged segment is reported to `on_damage` and
  /// skipped. Returns the number of frames passed to `sink`.
  std::size_t decode(const std::function<void(std::size_t, const Mesh&)>& sink,
                     const DecodeOptions& options = {},
                     const std::function<void(const SegmentInfo&, const DecodeError&)>& on_damage = {}) const;

 private:
  StreamReader() = default;
  void load();
  void scan();
  std::vector<std::uint8_t> read(std::uint64_t offset, std::uint64_t size, const std::string& what) const;
  /// Segment i's payload, its header and checksum checked; `what` names it in errors.
  std::vector<std::uint8_t> payload(std::size_t i, std::string& what) const;
  /// Segment i's header, checked against the index and the file's size.
  codec::SegmentHeader checked_header(std::size_t i, std::string& what) const;
  SegmentTexture parse_texture(const std::vector<std::uint8_t>& payload, std::size_t i,
                               const std::string& what, bool packets) const;
  SegmentTexture segment_texture_header(std::size_t i) const;

  std::string name_;
  std::shared_ptr<std::ifstream> file_;  // file-backed
  std::vector<std::uint8_t> memory_;     // memory-backed
  std::uint64_t size_ = 0;
  StreamInfo info_;
  std::vector<SegmentInfo> segments_;
};

}  // namespace tempomesh
