// Renditions of one tracked sequence (issue 15's bit-rate ladder) without
// tracking it again: a coarser key remeshed from the tracked key, each of its
// vertices fixed to a point of the tracked key's surface (a face and
// barycentric weights), so that every tracked frame of the group gives the
// coarse key's positions by interpolation. The coarse key's UVs come from the
// tracked key's (the remesher carries them), so it indexes the same atlas:
// one bake serves every rendition, resampled to each one's texture size.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/remesh/remesh.h"

#include <cstdint>
#include <vector>

namespace tempomesh {

/// A coarser key frame bound to a finer one (see the file comment).
class RenditionMap {
 public:
  /// Remeshes `fine_key` with `options` (its `target_ratio` is relative to
  /// `fine_key`'s vertices) and binds each new vertex to its nearest point of
  /// `fine_key`. Throws MeshError on an empty key.
  RenditionMap(const Mesh& fine_key, const RemeshOptions& options);

  /// The coarse key: connectivity, UVs, and its positions at the key frame.
  [[nodiscard]] const Mesh& key() const { return key_; }
  /// The coarse key's vertex positions for the fine key's vertices at
  /// `fine_positions` (one per fine vertex: a tracked frame). Throws MeshError
  /// on a count that is not the fine key's.
  [[nodiscard]] std::vector<Vec3> positions(const std::vector<Vec3>& fine_positions) const;
  /// The largest distance of a coarse vertex from the fine key's surface at
  /// the key frame (the remesher projects onto its input: about 0).
  [[nodiscard]] double max_binding_distance() const { return max_distance_; }
  [[nodiscard]] const RemeshReport& report() const { return report_; }

 private:
  Mesh key_;
  RemeshReport report_;
  std::size_t fine_vertices_ = 0;
  std::vector<Tri> corners_;  // per coarse vertex: the fine face's three vertices
  std::vector<Vec3> weights_;
  double max_distance_ = 0.0;
};

}  // namespace tempomesh
