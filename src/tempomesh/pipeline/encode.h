// The encoder (`tempomesh encode`): the run (pipeline/driver.h: read -> remesh the key
// frames -> track) into one sink, the stream (pipeline/group_writer.h: smooth each group's
// motion -> code, re-bake and code the textures), and the paper's Table 2 per frame. Memory
// holds one key-frame group.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/driver.h"
#include "tempomesh/pipeline/options.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/track/track.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `encode_sequence`: the run's (pipeline/options.h).
using EncodeOptions = PipelineOptions;

/// The paper's Table 2 for one frame.
struct FrameReport {
  std::size_t frame = 0;
  std::string input;            ///< The input frame's file name.
  std::size_t input_frame = 0;  ///< Its index in the input (a chunk's frames are some of it).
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
  /// The lag check: the share (0..1) of the decoded vertices farther than
  /// `EncodeReport::lag_bound` from the input's surface (GroupWriter::lagging).
  double lagging = 0.0;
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
  /// The lag check (no ground truth needed): the bound (`kLagTolerances` tolerances), the frames
  /// with more than 0.1 % of their decoded vertices beyond it, the largest share and its frame,
  /// the largest 99.9th percentile of the distances and its frame.
  double lag_bound = 0.0;
  std::size_t lagging_frames = 0;
  double lagging_max = 0.0, input_distance_p999_max = 0.0;
  std::size_t lagging_max_frame = 0, input_distance_p999_max_frame = 0;
  // Texture track.
  bool texture = false;
  VideoCodec texture_codec = VideoCodec::av1;
  int texture_width = 0, texture_height = 0;
  std::uint64_t texture_bytes = 0;  ///< Of all video packets.
  int texture_target_kbps = 0;      ///< The rate asked for (0: a constant quantizer).
  // Sound track.
  int sound_channels = 0;         ///< 0: none.
  int sound_kbps = 0;             ///< The Opus rate asked for.
  std::uint64_t sound_bytes = 0;  ///< Of all sound blocks (headers included).
  std::uint64_t sound_samples = 0;
};

/// Uncompressed size of a mesh: 12 bytes per position, 8 per UV, 12 per face
/// and per UV face (float32 and uint32).
std::uint64_t uncompressed_bytes(const Mesh& mesh);

class GroupWriter;

/// The sink that writes a run's groups to a .tmv stream (pipeline/group_writer.h) and
/// reports each frame (the paper's Table 2): `encode_sequence`'s, and any run's that wants
/// a stream (several of them, each at its own options, share one tracking).
class StreamSink : public GroupSink {
 public:
  /// A stream at `output` coded with `options` (their tracking is the run's); `on_frame` after
  /// each frame is written (a group's frames at its end).
  StreamSink(std::filesystem::path output, const PipelineOptions& options,
             std::function<void(const FrameReport&)> on_frame = {});
  ~StreamSink() override;
  StreamSink(const StreamSink&) = delete;
  StreamSink& operator=(const StreamSink&) = delete;
  void begin(const RunSetup& setup) override;
  void write(const TrackedGroup& group) override;
  void finish() override;
  /// Every frame written so far and the totals (`seconds` is the caller's to set).
  [[nodiscard]] const EncodeReport& report() const { return report_; }

 private:
  std::filesystem::path output_;
  PipelineOptions options_;
  std::function<void(const FrameReport&)> on_frame_;
  std::unique_ptr<GroupWriter> writer_;
  EncodeReport report_;
  double squares_ = 0.0;  // of the input distances
  std::size_t distance_frames_ = 0, vertices_ = 0;
};

/// Tracks `sequence` and writes it to `output` as a .tmv stream (written beside it and
/// renamed when complete). `on_frame` is called after each frame is written (a group's
/// frames at its end); `on_tracked(n)` after each frame read and handed to the tracker (n
/// frames so far: a progress bar's count). Throws Error naming the frame on bad input.
EncodeReport encode_sequence(const Sequence& sequence, const std::filesystem::path& output,
                             const EncodeOptions& options = {},
                             const std::function<void(const FrameReport&)>& on_frame = {},
                             const std::function<void(std::size_t)>& on_tracked = {});

}  // namespace tempomesh
