// Closest-point queries on a triangle mesh through a bounding volume hierarchy.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <vector>

namespace tempomesh {

/// The point of a mesh nearest to a query point.
struct ClosestPoint {
  double distance = 0.0;     ///< Unsigned distance, mesh units.
  Vec3 point = Vec3::Zero(); ///< The nearest surface point.
  std::uint32_t face = 0;    ///< The triangle it lies on.
  Vec3 barycentric = Vec3::Zero();  ///< Of `point` in `face` (sums to 1).
  double sign = 1.0;         ///< +1 outside, -1 inside, by the pseudo-normal of the nearest feature.
  double face_sign = 1.0;    ///< +1 / -1 by the normal of the nearest face alone (CloudCompare's rule).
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
  explicit TriangleBvh(const Mesh& mesh);

  /// Nearest point of the mesh to `p`. Thread-safe.
  [[nodiscard]] ClosestPoint closest(const Vec3& p) const;
  [[nodiscard]] std::size_t face_count() const { return tris_.size(); }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    std::uint32_t first = 0;  // leaf: first triangle in order_; inner: left child (right = left + 1)
    std::uint32_t count = 0;  // triangles in a leaf, 0 for an inner node
  };
  struct Triangle {
    Vec3 a, b, c;
  };
  std::uint32_t build(std::uint32_t begin, std::uint32_t end, std::vector<Vec3>& centroids);

  std::vector<Triangle> tris_;      // in leaf order
  std::vector<std::uint32_t> face_; // original face index of tris_[i]
  std::vector<Node> nodes_;
  // Pseudo-normals: per face, per face-corner (vertex) and per face-edge (k: corner k to k+1).
  std::vector<Vec3> face_normal_;
  std::vector<std::array<Vec3, 3>> vertex_normal_;
  std::vector<std::array<Vec3, 3>> edge_normal_;
};

/// Closest point on triangle (a, b, c) to p; returns the barycentric coordinates.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace tempomesh
