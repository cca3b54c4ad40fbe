// glTF 2.0 (.gltf/.glb) scenes and animation clips baked into meshes.
#pragma once

#include "tempomesh/core/mesh.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh {

/// One animation clip of a glTF file.
struct GltfClip {
  std::string name;       ///< May be empty in the file; then "clip<index>".
  double duration = 0.0;  ///< Seconds, from the latest keyframe time.
};

/// Most frames a baked clip may have (about 9 hours at 30 fps).
inline constexpr std::size_t kMaxGltfFrames = 1'000'000;
/// Most frames x vertices a baked clip may have (100 000 vertices for 100 000 frames).
inline constexpr double kMaxGltfVertexFrames = 1e10;

/// Options for `GltfAnimation`.
struct GltfAnimationOptions {
  /// Clip to bake, by name or by decimal index; empty: the first clip.
  std::string clip;
  /// Frames per second of the baked sequence. Default 30.
  double fps = 30.0;
  /// Merge vertices that glTF splits at UV/normal seams (by their position in
  /// the unanimated scene), so each frame is one connected surface; a node
  /// scaled to nothing at rest (shown only by the animation) keeps its vertices
  /// apart. Default on.
  bool weld_positions = true;
};

/// A glTF file loaded once, whose default scene is evaluated at any time of a
/// clip: node animation (TRS, all interpolations), skinning and morph targets.
/// Every frame has the same connectivity and vertex order, so vertex index is
/// an exact ground-truth correspondence between frames.
class GltfAnimation {
 public:
  /// Loads `path`. Throws IoError on an unreadable file, an unknown clip, JSON
  /// nested deeper than 256 levels, a node cycle, an accessor outside its
  /// buffer, or a clip longer than kMaxGltfFrames / kMaxGltfVertexFrames.
  /// A file without animations gives one frame, the static scene.
  explicit GltfAnimation(const std::filesystem::path& path, const GltfAnimationOptions& options = {});
  ~GltfAnimation();
  GltfAnimation(GltfAnimation&&) noexcept;
  GltfAnimation& operator=(GltfAnimation&&) noexcept;

  /// Every clip of the file.
  [[nodiscard]] const std::vector<GltfClip>& clips() const;
  /// Index into `clips()` of the clip being baked, -1 when the file has none.
  [[nodiscard]] int clip_index() const;
  /// floor(duration * fps) + 1 frames (1 for a file without animations).
  [[nodiscard]] std::size_t frame_count() const;
  /// Seconds of frame `i` into the clip.
  [[nodiscard]] double frame_time(std::size_t i) const;
  /// The scene at `frame_time(i)`, as one mesh.
  [[nodiscard]] Mesh frame(std::size_t i) const;
  /// The scene without animation (rest pose).
  [[nodiscard]] Mesh rest() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
