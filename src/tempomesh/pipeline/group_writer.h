// Tracked groups to a .tmv stream (the sink behind `encode` and each rendition of
// `package`): a group's trajectories smoothed along the surface (track/smooth.h), its key and
// inter frames coded, and with a texture track every frame's own texture re-baked onto the
// key's atlas at the decoded positions and the group coded as one closed group of pictures.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/image.h"
#include "tempomesh/pipeline/driver.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/texture/bake.h"
#include "tempomesh/video/video.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

namespace tempomesh {

/// A group's pictures in its key's UV layout: the remeshed frame's own texture resampled onto
/// the atlas, every other frame's own texture re-baked onto it (texture/bake.h).
struct GroupPictures {
  std::vector<Image> pictures;      ///< Per frame of the group.
  std::vector<BakeReport> reports;  ///< Per frame (the remeshed frame's is empty).
};

/// Bakes `group`'s pictures with `baker` (in frame order: a texel a frame does not show
/// keeps the frame before's colour): `layout` is the key's connectivity and UVs (the
/// decoder's, or the tracker's), `positions[k]` frame k's vertices in that layout.
GroupPictures bake_group(GroupBaker& baker, Mesh layout, const std::vector<std::vector<Vec3>>& positions,
                         const TrackedGroup& group);

/// What the texture track did with one frame.
struct WrittenTexture {
  std::size_t bytes = 0;       ///< The frame's packet.
  int quantizer = 0;           ///< Of its group.
  double bake_seconds = 0.0;   ///< Re-baking (0 for the remeshed frame: its own texture, resampled).
  double video_seconds = 0.0;  ///< The group's video coding, shared among its frames.
  BakeReport bake;
};

/// Writes tracked groups to a stream coded with a run's options. Memory: one group.
class GroupWriter {
 public:
  /// A stream at `path` (staged beside it, renamed by `finish`) coded with `options` in a
  /// run set up as `setup` (pipeline/driver.h's `stream_options`); with
  /// `options.texture.enabled`, a texture track. Key frames name their texture files relative
  /// to `texture_folder` (StreamWriterOptions::texture_folder; empty: the stream's).
  GroupWriter(const std::filesystem::path& path, const PipelineOptions& options, const RunSetup& setup,
              const std::filesystem::path& texture_folder = {});
  /// Codes `group`; returns what the stream writer did with each of its frames, in order.
  std::vector<WrittenFrame> write(const TrackedGroup& group);
  /// Writes the index and the header and moves the stream into place.
  void finish();

  /// With a texture track: what it did with each frame written so far, by frame number.
  [[nodiscard]] const std::vector<WrittenTexture>& textures() const { return textures_; }
  /// How far each frame written so far is, as decoded, from its input frame: the unsigned
  /// distances of its decoded vertices to the input's surface (mean, RMS, max; as
  /// `cloud_to_mesh`), by frame number: the tracking's error and the coding's together.
  [[nodiscard]] const std::vector<DistanceStats>& input_distances() const { return input_distances_; }
  /// ... and the share of its decoded vertices farther than `lag_bound()` from the input (0..1).
  [[nodiscard]] const std::vector<double>& lagging() const { return lagging_; }
  /// `kLagTolerances` times the run's tolerance.
  [[nodiscard]] double lag_bound() const { return lag_bound_; }
  /// Whether to measure them (default on; a writer whose caller does not read them saves the
  /// time).
  void measure_input(bool on) { measure_input_ = on; }
  [[nodiscard]] StreamWriter& stream() { return writer_; }

 private:
  void measure(std::size_t frame, const TriangleBvh* tree);

  StreamWriter writer_;
  bool smooth_;
  double normal_limit_;
  std::optional<VideoEncoderOptions> video_;
  std::unique_ptr<TextureRateControl> rate_;
  std::unique_ptr<GroupBaker> baker_;
  std::vector<WrittenTexture> textures_;
  std::vector<DistanceStats> input_distances_;
  std::vector<double> lagging_;
  double lag_bound_ = 0.0;
  bool measure_input_ = true;
};

}  // namespace tempomesh
