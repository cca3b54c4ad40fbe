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
/// record, 1.3 the sound track. A stream is written as the oldest minor version
/// that holds what it uses: without any of them, 1.0, byte for byte what a 1.0
/// encoder writes.
inline constexpr std::uint16_t kTmvVersionMinor = 3;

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

/// The sound track's codec ids (docs/FORMAT.md, "Sound block"): Opus (RFC 6716) is the only one.
inline constexpr std::uint32_t kSoundCodecOpus = 1;
/// The sound track's sample rate (Opus's own), samples per second per channel.
inline constexpr int kSoundRate = 48000;
/// Most channels a sound track has (mono or stereo).
inline constexpr int kMaxSoundChannels = 2;
/// Most samples one sound packet decodes to, per channel (Opus's longest packet, 120 ms).
inline constexpr std::uint32_t kMaxSoundPacketSamples = 5760;
/// Most samples a segment's sound holds, per channel (2 minutes: a key-frame group longer than
/// that carries no sound), and most it skips (1 s), so that a decoder's memory is bounded.
inline constexpr std::uint32_t kMaxSoundBlockSamples = 120 * 48000, kMaxSoundSkip = 48000;

/// A stream's sound track (version 1.3): each segment's sound, coded on its own.
struct SoundTrackInfo {
  std::uint32_t codec = 0;  ///< 0: no track; kSoundCodecOpus.
  int channels = 0;
  int rate = 0;               ///< kSoundRate.
  std::uint64_t samples = 0;  ///< Per channel, of the sound blocks found.
  std::uint64_t bytes = 0;    ///< Of the sound blocks found.
};

/// One segment's sound (docs/FORMAT.md, "Sound block"): the samples of the segment's time span,
/// coded on their own so that a decoder starting at the segment needs nothing before it. The
/// packets decode (with a fresh decoder) to `skip` samples that are thrown away (the encoder's
/// delay and the pre-roll that warms the decoder up), then the segment's `samples`, then at
/// most one packet's worth more, also thrown away.
struct SegmentSound {
  std::uint32_t codec = 0;
  int channels = 0;
  int rate = 0;
  std::uint64_t first_sample = 0;  ///< Of the stream's sound: where the segment's first frame starts.
  std::uint32_t samples = 0;       ///< Per channel: the segment's time span.
  std::uint32_t skip = 0;          ///< Decoded samples before the first (per channel).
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
  SoundTrackInfo sound;  ///< Version 1.3: the sound track (codec 0: none).
  [[nodiscard]] bool has_texture() const { return texture.codec != 0; }
  [[nodiscard]] bool has_sound() const { return sound.codec != 0; }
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
  /// Version 1.3 with a sound track: the bytes of the segment's sound block, which follows the
  /// segment at `offset + bytes` (0: none, or damaged), and where its samples lie.
  std::uint32_t sound_bytes = 0;
  std::uint64_t sound_first_sample = 0;
  std::uint32_t sound_samples = 0;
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
  /// A sound track (format 1.3): its channels (1 or 2); every segment then needs
  /// `StreamWriter::set_sound`. 0: none.
  int sound_channels = 0;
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
  /// The current segment's sound (`SegmentSound`: Opus, the writer's channels, the segment's
  /// frames' time span), given before the next `add_key` or `finish`, which throw without it
  /// when the track is on. `first_sample` must follow the previous segment's sound.
  void set_sound(SegmentSound sound);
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

/// The fixed part of a sound block's header (docs/FORMAT.md, "Sound block"): what a reader
/// learns of a segment's sound without reading its payload.
struct SoundBlockHeader {
  std::uint32_t segment = 0, first_frame = 0, frames = 0;
  std::uint64_t first_sample = 0;
  std::uint32_t samples = 0, payload = 0, crc = 0;
};
/// Bytes of a sound block's header.
inline constexpr std::size_t kSoundBlockHeaderSize = 40;

/// A sound block's bytes: the header (`segment`, its frames) and the payload of `sound`.
/// Throws Error on a packet that is empty or longer than the format allows, or a codec,
/// channel count or rate it does not take.
std::vector<std::uint8_t> sound_block_bytes(const SegmentSound& sound, std::uint32_t segment,
                                            std::uint32_t first_frame, std::uint32_t frames);
/// Parses a sound block's header (40 bytes at `p`); false when its magic or checksum is wrong.
bool parse_sound_block_header(const std::uint8_t* p, SoundBlockHeader& header);
/// A whole sound block (`sound_block_bytes`) renumbered for a join: its segment, first frame
/// and first sample set, its header checksum made anew; the payload is kept as it is. Throws
/// DecodeError when its header is damaged.
std::vector<std::uint8_t> renumber_sound_block(std::vector<std::uint8_t> block, std::uint32_t segment,
                                               std::uint32_t first_frame, std::uint64_t first_sample);
/// Where a whole sound block's parts lie (`sound_block_layout`): the segment's sound but for its
/// packets, which are (offset in the block, bytes) pairs.
struct SoundBlockLayout {
  SoundBlockHeader header;
  SegmentSound sound;  ///< Every field but `packets` (left empty).
  std::vector<std::pair<std::size_t, std::size_t>> packets;
};
/// The layout of a whole sound block (`size` bytes at `data`: header and payload, as a package's
/// sound file holds it), every count and size checked as `parse_sound_payload` checks them,
/// nothing copied (a browser hands the packets to its decoder as views). Throws DecodeError
/// starting with `what` on damage.
SoundBlockLayout sound_block_layout(const std::uint8_t* data, std::size_t size, const std::string& what);
/// Parses a whole sound block (`size` bytes at `data`: header and payload, as a package's sound
/// file holds it). Throws DecodeError starting with `what` on damage.
SegmentSound parse_sound_block(const std::uint8_t* data, std::size_t size, const std::string& what);
/// Parses a sound block's payload (`size` bytes at `data`, the header `header` already
/// parsed): every count checked against the bytes left and the format's limits, the checksum
/// against the header's. Throws DecodeError starting with `what` on damage.
SegmentSound parse_sound_payload(const std::uint8_t* data, std::size_t size, const SoundBlockHeader& header,
                                 const std::string& what);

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
  /// The sound of segment `i` (format 1.3 with a sound track; the packets are decoded by
  /// audio/opus.h). Throws DecodeError naming the file and segment on damage, when the segment's
  /// sound block is missing, or when the stream has no sound track.
  [[nodiscard]] SegmentSound segment_sound(std::size_t i) const;
  /// Segment `i`'s sound block as the stream holds it (header and payload, both checked);
  /// empty when the stream has no sound track. Throws DecodeError as `segment_sound`.
  [[nodiscard]] std::vector<std::uint8_t> sound_block(std::size_t i) const;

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
  /// 1.3: finds the sound block after each segment (a damaged one is left as none).
  void load_sound();

  std::string name_;
  std::shared_ptr<std::ifstream> file_;  // file-backed
  std::vector<std::uint8_t> memory_;     // memory-backed
  std::uint64_t size_ = 0;
  StreamInfo info_;
  std::vector<SegmentInfo> segments_;
};

}  // namespace tempomesh
