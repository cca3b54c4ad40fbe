// Re-baking: each tracked frame's own texture carried onto the key frame's UV
// atlas (the paper's Figure 14), so that a group of frames shares one layout.
#pragma once

#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace tempomesh {

class TriangleBvh;

/// Options for `KeyAtlas` and `KeyAtlas::bake`.
struct BakeOptions {
  /// Atlas size in texels; 0 takes the size of the texture baked from.
  int width = 0, height = 0;
  /// Texels this far outside the charts (8-neighbour steps, at most 254) take,
  /// ring by ring, the mean colour of their neighbours in the charts or the
  /// rings before, so that mip-mapping and 4:2:0 chroma do not bleed across
  /// seams. Default 8.
  int gutter = 8;
  /// A texel whose nearest point on the frame's surface is farther than this
  /// (mesh units) shows a part the frame does not have: it keeps the previous
  /// colour. 0: 1 % of the key's bounding-box diagonal.
  double max_distance = 0.0;
  /// ... and so does one whose key surface and nearest frame face turn more than
  /// this from each other (degrees): the other side of a thin part, a hand on
  /// the body. Default 60.
  double max_normal_angle = 60.0;
  /// Look every texel up in the frame's tree (`TriangleBvh::closest`). Off
  /// (default): a texel's nearest point is found by a walk over the frame's
  /// faces from where its neighbour's (the first texel of a key face: from its
  /// centre's nearest face) ended (spatial/walk.h), and looked up in the tree
  /// only when the walk fails or its point fails the checks, so that only the
  /// exact answer refuses a texel (`BakeReport::searched` counts those).
  bool exact = false;
};

/// What one `bake` did, in texels.
struct BakeReport {
  std::size_t covered = 0;      ///< Texels inside the key's charts.
  std::size_t transferred = 0;  ///< Of those, sampled from the frame's texture.
  std::size_t kept = 0;         ///< Of those, too far or turned away: the previous colour kept.
  std::size_t gutter = 0;       ///< Texels filled from the charts around them.
  std::size_t searched = 0;     ///< Texels looked up in the frame's tree (see `BakeOptions::exact`).
  double seconds = 0.0;
};

/// The key frame's UV layout rasterized once (which key triangle, and where in
/// it, each texel centre lies; the gutter's fill order), for baking every frame
/// of its group into it. Texel (x, y) has its centre at u = (x + 1/2) / width,
/// v = 1 - (y + 1/2) / height, as `sample_bilinear` reads it.
class KeyAtlas {
 public:
  /// `key` must have UVs (`uv_faces`); throws MeshError otherwise or when the
  /// size is not positive.
  KeyAtlas(const Mesh& key, int width, int height, const BakeOptions& options = {});
  ~KeyAtlas();
  KeyAtlas(KeyAtlas&&) noexcept;
  KeyAtlas& operator=(KeyAtlas&&) noexcept;

  [[nodiscard]] int width() const;
  [[nodiscard]] int height() const;
  [[nodiscard]] std::size_t covered_texels() const;

  /// The texture of `frame` (a captured frame with its own UVs and `texture`)
  /// in the key's layout, with the key's vertices at `positions` (the key
  /// deformed into that frame: one point per key vertex). For each covered
  /// texel: its point on the deformed key, the nearest point on `frame`
  /// (`frame_bvh`, built on `frame`), that point's UV in the frame's atlas, a
  /// bilinear sample there (`BakeOptions::exact`). Texels the checks refuse keep
  /// `previous`'s colour (black without one); then the gutter is filled. Parallel over texels.
  [[nodiscard]] Image bake(const std::vector<Vec3>& positions, const Mesh& frame,
                           const TriangleBvh& frame_bvh, const Image& texture,
                           const Image* previous = nullptr, BakeReport* report = nullptr) const;

  /// Fills the gutter of `image` (the key's size) from its chart texels.
  void fill_gutter(Image& image) const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Re-bakes a tracked sequence group by group: at each key frame its own
/// texture starts the group (the remeshed key's UVs index the key frame's
/// atlas as they are); every following frame's texture is baked into that
/// layout, texels the frame does not show keeping the group's last colour.
class GroupBaker {
 public:
  explicit GroupBaker(const BakeOptions& options = {}) : options_(options) {}

  /// Starts a group at key frame `key` (with UVs) and its texture; returns the
  /// group's first texture (that texture at the atlas size, its gutter filled
  /// as every baked frame's is).
  const Image& key(const Mesh& key, Image texture);
  /// The texture of a tracked frame of the current group: the key deformed to
  /// `positions`, `frame` the captured frame and `texture` its own image;
  /// `frame_bvh` a tree built on `frame` when the caller has one (the
  /// tracker's, `TrackedFrame::frame_bvh`), else one is built (10 ms on a
  /// Liam frame). Throws MeshError before the first key.
  const Image& frame(const std::vector<Vec3>& positions, const Mesh& frame, const Image& texture,
                     BakeReport* report = nullptr, const TriangleBvh* frame_bvh = nullptr);

 private:
  BakeOptions options_;
  std::unique_ptr<KeyAtlas> atlas_;
  Image last_;
};

}  // namespace tempomesh
