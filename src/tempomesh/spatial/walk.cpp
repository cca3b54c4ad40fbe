#include "tempomesh/spatial/walk.h"

#include "tempomesh/core/topology.h"

#include <cmath>

namespace tempomesh {

bool FaceWalker::valid(const Tri& t) const {
  return t[0] < pos_.size() && t[1] < pos_.size() && t[2] < pos_.size();
}

FaceWalker::FaceWalker(const Mesh& mesh) : pos_(mesh.positions), faces_(mesh.faces) {
  // Faces with a corner out of range are never entered (no list holds them; `walk` refuses them as a start).
  VertexFaces around = vertex_faces(mesh);
  first_ = std::move(around.first);
  around_ = std::move(around.face);
  // The face across each edge (corner k to k + 1): the one other face around corner k that has corner
  // k + 1 too; none on a boundary or where more than two faces share the edge.
  across_.assign(3 * faces_.size(), kNone);
  for (std::size_t f = 0; f < faces_.size(); ++f) {
    const Tri& t = faces_[f];
    if (!valid(t)) continue;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      std::uint32_t other = kNone;
      int count = 0;
      for (std::uint32_t i = first_[a]; i < first_[a + 1]; ++i) {
        const std::uint32_t g = around_[i];
        const Tri& u = faces_[g];
        if (g != f && (u[0] == b || u[1] == b || u[2] == b)) {
          other = g;
          ++count;
        }
      }
      if (count == 1) across_[3 * f + static_cast<std::size_t>(k)] = other;
    }
  }
}

bool FaceWalker::walk(const Vec3& p, std::uint32_t start, ClosestPoint& out, int max_steps) const {
  if (start >= faces_.size()) return false;
  auto test = [&](std::uint32_t f, Vec3& bary) {
    const Tri& t = faces_[f];
    const Vec3 &a = pos_[t[0]], &b = pos_[t[1]], &c = pos_[t[2]];
    bary = closest_point_on_triangle(p, a, b, c);
    return (p - (bary[0] * a + bary[1] * b + bary[2] * c)).squaredNorm();
  };
  if (!valid(faces_[start])) return false;
  std::uint32_t face = start;
  Vec3 bary;
  double best = test(face, bary);
  for (int step = 0;; ++step) {
    // Inside the face: no face around it comes closer without crossing it first.
    if (bary[0] > 0 && bary[1] > 0 && bary[2] > 0) break;
    if (step == max_steps) return false;
    // On an edge: the face across it; on a corner: the faces around that vertex.
    const Tri& t = faces_[face];
    std::uint32_t next = face;
    Vec3 next_bary = bary;
    double next_best = best;
    auto consider = [&](std::uint32_t g) {
      if (g == face || g == kNone) return;
      Vec3 b;
      const double d = test(g, b);
      if (d < next_best) {  // strictly closer: the walk cannot cycle
        next_best = d;
        next = g;
        next_bary = b;
      }
    };
    const int zeros = int{!(bary[0] > 0)} + int{!(bary[1] > 0)} + int{!(bary[2] > 0)};
    if (zeros == 1) {
      const int k = !(bary[0] > 0) ? 0 : !(bary[1] > 0) ? 1 : 2;  // the edge opposite corner k
      consider(across_[3 * std::size_t{face} + static_cast<std::size_t>((k + 1) % 3)]);
    } else {
      const std::size_t k = bary[0] > 0 ? 0 : bary[1] > 0 ? 1 : 2;
      const std::uint32_t v = t[k];
      for (std::uint32_t i = first_[v]; i < first_[v + 1]; ++i) consider(around_[i]);
    }
    if (next == face) break;  // a local minimum on an edge or a corner (a ridge of the surface)
    face = next;
    bary = next_bary;
    best = next_best;
  }
  const Tri& t = faces_[face];
  out.face = face;
  out.barycentric = bary;
  out.point = bary[0] * pos_[t[0]] + bary[1] * pos_[t[1]] + bary[2] * pos_[t[2]];
  out.distance = std::sqrt(best);
  out.sign = out.face_sign = 1.0;
  return true;
}

}  // namespace tempomesh
