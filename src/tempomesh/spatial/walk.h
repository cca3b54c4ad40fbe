// Nearest points found by walking over a mesh's faces from a nearby start,
// for many queries that move a little from one to the next (the texels of a
// triangle): a few point-triangle tests instead of a tree descent each.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/bvh.h"

#include <cstdint>
#include <vector>

namespace tempomesh {

/// Walks over the faces of a mesh towards the point nearest to a query: from a
/// start face, to the face across the current nearest point's edge (or around
/// its vertex) that comes closer, until none does. The answer is a local minimum of the
/// distance over the faces connected to the start through shared vertices: the
/// global nearest point (`TriangleBvh::closest`) when the start is near it and
/// no other sheet of the surface comes between (the other side of a thin
/// part), so a caller checks what it gets and asks the tree otherwise.
/// Keeps a copy of the positions and faces; the mesh may be destroyed.
class FaceWalker {
 public:
  explicit FaceWalker(const Mesh& mesh);

  /// The locally nearest point to `p` from face `start` (`sign` fields +1).
  /// Returns false, leaving `out` unspecified, when `start` is out of range or
  /// the walk takes more than `max_steps` moves.
  bool walk(const Vec3& p, std::uint32_t start, ClosestPoint& out, int max_steps = 32) const;

 private:
  static constexpr std::uint32_t kNone = UINT32_MAX;
  [[nodiscard]] bool valid(const Tri& t) const;
  std::vector<Vec3> pos_;
  std::vector<Tri> faces_;
  std::vector<std::uint32_t> first_, around_;  // faces around vertex v: around_[first_[v] .. first_[v + 1])
  std::vector<std::uint32_t> across_;          // face across edge k of face f: across_[3 f + k]
};

}  // namespace tempomesh
