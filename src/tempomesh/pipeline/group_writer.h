// Tracked frames to a .tmv stream, group by group: a key-frame group's inter
// frames are held until the group ends, their vertex trajectories smoothed
// along the surface, then coded.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/track/track.h"

#include <filesystem>
#include <vector>

namespace tempomesh {

/// How far smoothing may move a vertex across the surface, as a share of the tolerance.
inline constexpr double kSmoothNormalShare = 0.5;

/// Smooths the vertex trajectories of one group (`frames[k]` is frame k + 1
/// after the key, `normals[k]` its unit vertex normals): freely along the
/// surface, by at most `normal_limit` across it; see `EncodeOptions::smooth_motion`.
/// The key is not moved.
void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit);

/// Writes tracked frames to a stream group by group: the inter frames of a
/// group are held until its end so that their motion can be smoothed
/// (`smooth_along_surface`), then coded. Memory: one group.
class GroupWriter {
 public:
  GroupWriter(const std::filesystem::path& path, const StreamWriterOptions& options, bool smooth = true);
  /// Takes the next tracked frame; returns the frames this call wrote (a key
  /// frame writes the previous group, then itself).
  std::vector<WrittenFrame> push(const TrackedFrame& frame);
  /// Writes the last group, the index and the header; returns the frames written.
  std::vector<WrittenFrame> finish();
  [[nodiscard]] StreamWriter& stream() { return writer_; }

 private:
  std::vector<WrittenFrame> flush();
  StreamWriter writer_;
  bool smooth_;
  double normal_limit_;
  std::vector<Vec3> key_;
  std::vector<std::vector<Vec3>> positions_, normals_;
};

}  // namespace tempomesh
