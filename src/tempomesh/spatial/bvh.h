// Closest-point queries on a triangle mesh through a bounding volume hierarchy.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <vector>

namespace tempomesh {

/// The point of a mesh nearest to a query point.
struct ClosestPoint {
  double distance = 0.0;            ///< Unsigned distance, mesh units.
  Vec3 point = Vec3::Zero();        ///< The nearest surface point.
  std::uint32_t face = 0;           ///< The triangle it lies on.
  Vec3 barycentric = Vec3::Zero();  ///< Of `point` in `face` (sums to 1).
  double sign = 1.0;                ///< +1 outside, -1 inside, by the pseudo-normal of the nearest feature.
  double face_sign = 1.0;  ///< +1 / -1 by the normal of the nearest face alone (CloudCompare's rule).
};

/// Axis-aligned bounding box tree over the triangles of a mesh, for
/// closest-point queries (median split on the longest axis, 4 triangles per
/// leaf). The sign of a query is taken from the angle-weighted pseudo-normal
/// of the nearest feature (face, edge or vertex; Baerentzen and Aanaes 2005),
/// which is the correct inside/outside test on closed meshes and agrees with
/// the nearest face's normal wherever the nearest point is inside a face.
/// Keeps a reference to nothing: the mesh may be destroyed after construction.
class TriangleBvh {
 public:
  /// Builds the tree. Without `signs` no pseudo-normals are kept (less memory;
  /// `sign` and `face_sign` of the results are then always +1).
  explicit TriangleBvh(const Mesh& mesh, bool signs = true);

  /// Nearest point of the mesh to `p`. Thread-safe.
  [[nodiscard]] ClosestPoint closest(const Vec3& p) const { return closest(p, UINT32_MAX); }
  /// The same, with a guess: `hint_face` (a face index, or UINT32_MAX for
  /// none) is tried first, which prunes most of the tree when the answer is
  /// near it (a point that moved a little since its last query).
  [[nodiscard]] ClosestPoint closest(const Vec3& p, std::uint32_t hint_face) const;
  /// The same as `closest(p)`, bit for bit, faster when `near_face` (a face
  /// index, or UINT32_MAX for none) is near the answer: its distance bounds
  /// the search, which then skips every part of the tree beyond it (a point
  /// that moved a little since its last query). Unlike a hint it is not
  /// tried first, so where faces tie the same one is found as without it.
  /// (The one exception: on a nearly degenerate face rounding can put the
  /// point `closest` computes off the face, nearer than the face itself; such
  /// a point may be missed here, and the true nearest point found instead.)
  [[nodiscard]] ClosestPoint closest_bounded(const Vec3& p, std::uint32_t near_face) const;
  /// The nearest point among the faces f with group[f] == wanted (`group`
  /// has one entry per face), e.g. within one UV chart. Distance is infinite
  /// when no face is in the group.
  [[nodiscard]] ClosestPoint closest_in_group(const Vec3& p, std::uint32_t hint_face,
                                              const std::vector<std::uint32_t>& group,
                                              std::uint32_t wanted) const;
  [[nodiscard]] std::size_t face_count() const { return tri_.size(); }

 private:
  struct Node {
    Vec3 lo, hi;
    std::uint32_t first = 0;  // leaf: first triangle in tri_; inner: left child (right = left + 1)
    std::uint32_t count = 0;  // triangles in a leaf, 0 for an inner node
  };
  /// Pseudo-normals of one triangle: its face, and its edges (k: corner k to k + 1).
  struct SignNormals {
    Eigen::Vector3f face;
    Eigen::Vector3f edge[3];
  };
  void build(const Mesh& mesh);
  template <typename Accept>
  ClosestPoint search(const Vec3& p, std::uint32_t hint_face, std::uint32_t near_face, Accept&& accept) const;

  std::vector<Vec3> pos_;            // the mesh's positions
  std::vector<Tri> tri_;             // vertex indices, in leaf order
  std::vector<std::uint32_t> face_;  // original face index of tri_[i]
  std::vector<std::uint32_t> slot_;  // leaf-order index of each original face
  std::vector<Node> nodes_;
  double margin_ = 0.0;            // far above the rounding of a distance: 2^-30 of the largest coordinate
  std::vector<SignNormals> sign_;  // per tri_ entry, when signs are kept
  std::vector<Eigen::Vector3f> vertex_normal_;  // per vertex, angle-weighted, when signs are kept
};

/// Closest point on triangle (a, b, c) to p; returns the barycentric coordinates.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace tempomesh
