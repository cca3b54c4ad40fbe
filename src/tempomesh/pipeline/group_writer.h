// Tracked frames to a .tmv stream, group by group: a key-frame group's inter
// frames are held until the group ends, their vertex trajectories smoothed
// along the surface, then coded.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/texture/bake.h"
#include "tempomesh/track/track.h"
#include "tempomesh/video/video.h"

#include <memory>
#include <optional>
#include <string>

#include <filesystem>
#include <vector>

namespace tempomesh {

/// Frame `i` of a sequence of `count` given to the tracker: the frames tracked by now (after the
/// last frame, also those still held, `Tracker::finish`). A tracking error becomes an Error
/// naming frame `i` and its file (`name`).
std::vector<TrackedFrame> track_frame(Tracker& tracker, std::shared_ptr<const Mesh> frame, std::size_t i,
                                      std::size_t count, const std::string& name);

/// How far smoothing may move a vertex across the surface, as a share of the tolerance.
inline constexpr double kSmoothNormalShare = 0.5;

/// Smooths the vertex trajectories of one group (`frames[k]` is frame k + 1
/// after the key, `normals[k]` its unit vertex normals): freely along the
/// surface, by at most `normal_limit` across it; see `EncodeOptions::smooth_motion`.
/// The key is not moved.
void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit);

/// The texture track of a `GroupWriter`: the group's remeshed frame's own
/// texture is its atlas (`TrackedFrame::remeshed`; the key frame when none is
/// marked); each other frame's own texture is re-baked onto it (texture/bake.h)
/// at the decoded positions; then the group is coded as video (video/video.h).
struct GroupTextureOptions {
  VideoEncoderOptions video;  ///< Codec, picture size (the atlas size), rate.
  BakeOptions bake;           ///< The atlas size is the video's.
};

/// What the texture track did with one frame.
struct WrittenTexture {
  std::size_t bytes = 0;       ///< The frame's packet.
  int quantizer = 0;           ///< Of its group.
  double bake_seconds = 0.0;   ///< Re-baking (0 for the remeshed frame: its own texture, resampled).
  double video_seconds = 0.0;  ///< The group's video coding, shared among its frames.
  BakeReport bake;
};

/// Writes tracked frames to a stream group by group: the inter frames of a
/// group are held until its end so that their motion can be smoothed
/// (`smooth_along_surface`), then coded. Memory: one group, with its input
/// frames' trees while `measure_input` is on (with a texture track, also the
/// group's captured frames and their textures).
class GroupWriter {
 public:
  /// With `texture`, the stream has a texture track (`options.texture_*` are set from it).
  GroupWriter(const std::filesystem::path& path, const StreamWriterOptions& options, bool smooth = true,
              const std::optional<GroupTextureOptions>& texture = std::nullopt);
  /// Takes the next tracked frame; returns the frames this call wrote (a key
  /// frame writes the previous group, then itself). With a texture track,
  /// `captured` is the input frame and `texture` its own image; a key frame
  /// is returned with the rest of its group. The frame's tree (`TrackedFrame::frame_bvh`) is kept
  /// for re-baking it at the group's end.
  std::vector<WrittenFrame> push(const TrackedFrame& frame, const Mesh* captured = nullptr,
                                 Image texture = {});
  /// The same with the captured frame and its texture shared (several writers
  /// of one tracking, `package_sequence`, hold one copy).
  std::vector<WrittenFrame> push(const TrackedFrame& frame, std::shared_ptr<const Mesh> captured,
                                 std::shared_ptr<const Image> texture);
  /// With a texture track: what it did with each frame written so far, by frame number.
  [[nodiscard]] const std::vector<WrittenTexture>& textures() const { return textures_; }
  /// How far each frame written so far is, as decoded, from its input frame: the
  /// unsigned distances of its decoded vertices to the input's surface (mean,
  /// RMS, max; as `cloud_to_mesh`), by frame number. What a user compares:
  /// the tracking's error and the coding's together. Frames pushed without
  /// their input (`TrackedFrame::input` null) have count 0.
  [[nodiscard]] const std::vector<DistanceStats>& input_distances() const { return input_distances_; }
  /// Whether to measure them (default on; a writer whose caller does not read them, or a
  /// second writer of one tracking, saves the trees and the time).
  void measure_input(bool on) { measure_input_ = on; }
  /// Writes the last group, the index and the header; returns the frames written.
  std::vector<WrittenFrame> finish();
  [[nodiscard]] StreamWriter& stream() { return writer_; }

 private:
  std::vector<WrittenFrame> flush();
  static StreamWriterOptions with_texture(StreamWriterOptions options,
                                          const std::optional<GroupTextureOptions>& texture);
  StreamWriter writer_;
  bool smooth_;
  double normal_limit_;
  std::vector<Vec3> key_;
  std::vector<std::vector<Vec3>> positions_, normals_;
  // Texture track.
  std::optional<GroupTextureOptions> texture_;
  std::unique_ptr<TextureRateControl> rate_;
  std::unique_ptr<GroupBaker> baker_;
  std::optional<WrittenFrame> key_written_;
  Mesh key_decoded_;                        // the key as decoded (its UVs lay out the atlas)
  std::vector<std::vector<Vec3>> decoded_;  // per frame of the group (the key first), decoded
  std::size_t atlas_slot_ = 0;              // the frame whose own texture is the atlas
  // Per frame of the group, the key first.
  std::vector<std::shared_ptr<const Mesh>> captured_;
  std::vector<std::shared_ptr<const Image>> captured_textures_;
  std::vector<std::shared_ptr<const TriangleBvh>> captured_trees_;
  std::vector<WrittenTexture> textures_;
  // The input frames' trees, per inter frame of the group, and the distances measured with them.
  std::vector<std::shared_ptr<const TriangleBvh>> input_trees_;
  std::vector<DistanceStats> input_distances_;
  bool measure_input_ = true;
  void measure(std::size_t frame, const TriangleBvh* tree);
};

}  // namespace tempomesh
