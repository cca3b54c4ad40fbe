// The encoder's pipeline (`tempomesh encode`): read -> remesh the key frames
// -> track -> smooth each group's motion -> code. Frames are read, tracked and
// written one at a time; memory holds one key-frame group.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/group_writer.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/track/track.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// The texture track of `encode_sequence` (docs/FORMAT.md, "Texture track").
struct EncodeTextureOptions {
  /// Re-bake every frame's own texture onto its key frame's atlas and code the
  /// atlases as video. Every frame needs a texture (`Mesh::texture_path`).
  bool enabled = false;
  VideoCodec codec = VideoCodec::av1;
  /// The atlas's longest side, texels (the other in proportion; both even).
  /// 0: the first frame's texture size, at most `kDefaultMaxTextureSide`.
  int size = 0;
  int bitrate_kbps = 2000;  ///< Target bit rate of the texture track, kbit/s.
  int quantizer = -1;       ///< >= 0: constant quality at this quantizer instead (0..63).
  int speed = -1;           ///< Encoder speed (VideoEncoderOptions::speed).
  BakeOptions bake;         ///< Re-baking (its size is the atlas's).
};

/// Largest default atlas side (a bigger input texture is scaled down to it).
inline constexpr int kDefaultMaxTextureSide = 2048;

/// Options for `encode_sequence`.
struct EncodeOptions {
  TrackOptions track;  ///< Key-frame rules, remeshing and deformation.
  /// Largest distance of a decoded vertex from the tracked one, in the
  /// sequence's units. 0: `kDefaultToleranceShare` of the first frame's
  /// bounding-box diagonal (D1 PSNR >= 70 dB against the input on the data in
  /// docs/BENCHMARKS.md).
  double tolerance = 0.0;
  int uv_bits = 12;  ///< UV quantization bits (over the UVs' range).
  double fps = 0.0;  ///< 0: the sequence's own rate, else 30.
  /// Smooth each tracked vertex's motion over time (binomial window of five
  /// frames within its group): along the surface freely, across it by at most
  /// `kSmoothNormalShare` of the tolerance. The shape stays within that bound,
  /// the vertices stop jittering (the capture's per-frame triangulation
  /// noise), and inter frames need far fewer corrections. Default on.
  bool smooth_motion = true;
  EncodeTextureOptions texture;
};

/// The default tolerance as a share of the bounding-box diagonal.
inline constexpr double kDefaultToleranceShare = 2.5e-4;

/// The paper's Table 2 for one frame.
struct FrameReport {
  std::size_t frame = 0;
  std::string input;  ///< The input frame's file name.
  bool key = false;
  KeyRule rule = KeyRule::none;
  // Raw: the input frame.
  std::uint64_t raw_file_bytes = 0;  ///< Size of the input file (0 for a baked glTF clip).
  std::size_t raw_vertices = 0, raw_faces = 0;
  std::uint64_t raw_bytes = 0;  ///< Uncompressed size: float32 positions and UVs, uint32 indices.
  // Remeshed: the frame with the key's connectivity.
  std::size_t remeshed_vertices = 0, remeshed_faces = 0;
  std::uint64_t remeshed_bytes = 0;  ///< Uncompressed, as raw_bytes.
  // Residual: what the stream holds for the frame.
  std::size_t residual_vertices = 0, residual_faces = 0;
  std::uint64_t bytes = 0;  ///< Bytes of the frame in the stream.
  int predictor = 0;
  double track_error = 0.0;  ///< Mean distance of the tracked vertices to the input frame.
  /// The decoded frame's vertices to the input frame's surface (unsigned: mean,
  /// RMS, max): tracking, smoothing and coding together (GroupWriter::input_distances).
  DistanceStats input_distance;
  double seconds = 0.0;  ///< Tracking and coding.
  // Texture track (0 without one).
  std::uint64_t texture_bytes = 0;  ///< The frame's video packet.
  int texture_quantizer = 0;
  double bake_seconds = 0.0, video_seconds = 0.0;
  std::size_t texels_kept = 0;  ///< Texels that kept the previous frame's colour (BakeReport::kept).
};

/// Totals of an encode run.
struct EncodeReport {
  std::vector<FrameReport> frames;
  std::size_t key_frames = 0;
  double tolerance = 0.0, step = 0.0;
  std::uint64_t stream_bytes = 0;  ///< The whole file (header and index included).
  std::uint64_t raw_file_bytes = 0, raw_bytes = 0, remeshed_bytes = 0;
  std::size_t raw_faces = 0, raw_vertices = 0, remeshed_vertices = 0, remeshed_faces = 0;
  std::size_t residual_vertices = 0, residual_faces = 0;
  double seconds = 0.0;
  std::string units;
  double fps = 0.0;  ///< Of the stream.
  /// The decoded frames against the input frames (FrameReport::input_distance):
  /// the mean over frames of each frame's mean and the RMS over every decoded
  /// vertex of the sequence; the largest distance and its frame.
  double input_distance_mean = 0.0, input_distance_rms = 0.0, input_distance_max = 0.0;
  std::size_t input_distance_max_frame = 0;
  // Texture track.
  bool texture = false;
  VideoCodec texture_codec = VideoCodec::av1;
  int texture_width = 0, texture_height = 0;
  std::uint64_t texture_bytes = 0;  ///< Of all video packets.
};

/// Uncompressed size of a mesh: 12 bytes per position, 8 per UV, 12 per face
/// and per UV face (float32 and uint32).
std::uint64_t uncompressed_bytes(const Mesh& mesh);

/// The chunk record (codec/stream.h) that `encode_sequence` writes for `sequence`:
/// none for a whole input, else where the selected frames lie in it. Throws Error
/// when the input has more frames than a stream can count.
std::optional<ChunkInfo> chunk_info(const Sequence& sequence);

/// Tracks `sequence` and writes it to `output` as a .tmv stream. `on_frame` is
/// called after each frame is written (inter frames wait for the end of their
/// group); `on_tracked(n)` after each frame read and handed to the tracker (n
/// frames so far: a progress bar's count). Throws Error naming the frame on bad
/// input; the output file is then incomplete (the caller removes it).
EncodeReport encode_sequence(const Sequence& sequence, const std::filesystem::path& output,
                             const EncodeOptions& options = {},
                             const std::function<void(const FrameReport&)>& on_frame = {},
                             const std::function<void(std::size_t)>& on_tracked = {});

}  // namespace tempomesh
