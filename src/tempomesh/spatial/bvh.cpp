#include "tempomesh/spatial/bvh.h"

#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace tempomesh {
namespace {

constexpr std::uint32_t kLeafSize = 4;

double box_distance_sq(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const Vec3 d = (lo - p).cwiseMax(Vec3::Zero()).cwiseMax(p - hi);
  return d.squaredNorm();
}

/// Nodes of the tree over n triangles: median splits until at most kLeafSize remain.
std::size_t node_count(std::uint32_t n) {
  if (n <= kLeafSize) return 1;
  return 1 + node_count(n / 2) + node_count(n - n / 2);
}

}  // namespace

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Voronoi-region walk (Ericson, Real-Time Collision Detection, 5.1.5).
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = va + vb + vc;
  if (!(denom > 0)) {
    // Degenerate triangle: nearest of its three edges' end points.
    const double da = (p - a).squaredNorm(), db = (p - b).squaredNorm(), dc = (p - c).squaredNorm();
    if (da <= db && da <= dc) return {1, 0, 0};
    return db <= dc ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
  }
  const double v = vb / denom, w = vc / denom;
  return {1 - v - w, v, w};
}

TriangleBvh::TriangleBvh(const Mesh& mesh, bool signs) : pos_(mesh.positions) {
  const std::size_t nf = mesh.faces.size(), nv = mesh.positions.size();
  for (const Vec3& q : pos_) margin_ = std::max(margin_, q.cwiseAbs().maxCoeff());
  margin_ = std::ldexp(margin_, -30);
  face_.resize(nf);
  std::iota(face_.begin(), face_.end(), 0u);
  nodes_.reserve(node_count(static_cast<std::uint32_t>(nf)));
  nodes_.emplace_back();
  if (nf > 0) build(mesh);
  tri_.resize(nf);
  slot_.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    tri_[i] = mesh.faces[face_[i]];
    slot_[face_[i]] = static_cast<std::uint32_t>(i);
  }
  // Node boxes, bottom-up over the (now ordered) triangles.
  for (std::size_t n = nodes_.size(); n-- > 0;) {
    Node& node = nodes_[n];
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        for (std::uint32_t v : tri_[i]) {
          lo = lo.cwiseMin(pos_[v]);
          hi = hi.cwiseMax(pos_[v]);
        }
      }
      node.lo = lo;
      node.hi = hi;
    } else if (nf > 0) {
      node.lo = nodes_[node.first].lo.cwiseMin(nodes_[node.first + 1].lo);
      node.hi = nodes_[node.first].hi.cwiseMax(nodes_[node.first + 1].hi);
    }
  }
  if (!signs) return;
  // Pseudo-normals (angle-weighted at vertices, summed face normals on edges).
  const std::vector<Vec3> fn = face_normals(mesh);
  std::vector<Vec3> vn(nv, Vec3::Zero());
  for (std::size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = pos_[t[k]];
      const Vec3 e1 = pos_[t[(k + 1) % 3]] - p, e2 = pos_[t[(k + 2) % 3]] - p;
      const double n1 = e1.norm(), n2 = e2.norm();
      const double angle = n1 > 0 && n2 > 0 ? std::acos(std::clamp(e1.dot(e2) / (n1 * n2), -1.0, 1.0)) : 0.0;
      vn[t[k]] += angle * fn[f];
    }
  }
  vertex_normal_.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) vertex_normal_[v] = vn[v].cast<float>();
  // Edge pseudo-normals: the faces around each vertex, searched for the edge's other end.
  const VertexFaces vf = vertex_faces(mesh);
  const std::vector<std::uint32_t>&first = vf.first, &around = vf.face;
  sign_.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    const std::uint32_t f = face_[i];
    const Tri& t = mesh.faces[f];
    sign_[i].face = fn[f].cast<float>();
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      Vec3 sum = fn[f];
      for (std::uint32_t j = first[a]; j < first[a + 1]; ++j) {
        const std::uint32_t g = around[j];
        const Tri& u = mesh.faces[g];
        if (g != f && (u[0] == b || u[1] == b || u[2] == b)) sum += fn[g];
      }
      sign_[i].edge[k] = sum.cast<float>();
    }
  }
}

void TriangleBvh::build(const Mesh& mesh) {
  // Median splits on the longest axis of the centroids' box, partitioning a
  // compact copy of the centroids (contiguous, no indirection: cache-friendly).
  struct Item {
    float c[3];
    std::uint32_t face;
  };
  const auto n = static_cast<std::uint32_t>(mesh.faces.size());
  std::vector<Item> items(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Tri& t = mesh.faces[i];
    const Vec3 c = (pos_[t[0]] + pos_[t[1]] + pos_[t[2]]) / 3.0;
    items[i] = {{static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())}, i};
  }
  // Iterative to keep the stack flat on large meshes; node 0 is the root.
  struct Task {
    std::uint32_t node, begin, end;
  };
  std::vector<Task> stack = {{0, 0, n}};
  while (!stack.empty()) {
    const Task t = stack.back();
    stack.pop_back();
    if (t.end - t.begin <= kLeafSize) {
      nodes_[t.node].first = t.begin;
      nodes_[t.node].count = t.end - t.begin;
      continue;
    }
    float lo[3] = {items[t.begin].c[0], items[t.begin].c[1], items[t.begin].c[2]},
          hi[3] = {lo[0], lo[1], lo[2]};
    for (std::uint32_t i = t.begin + 1; i < t.end; ++i) {
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], items[i].c[k]);
        hi[k] = std::max(hi[k], items[i].c[k]);
      }
    }
    int axis = 0;
    for (int k = 1; k < 3; ++k) {
      if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
    }
    const std::uint32_t mid = t.begin + (t.end - t.begin) / 2;
    std::nth_element(items.begin() + t.begin, items.begin() + mid, items.begin() + t.end,
                     [axis](const Item& a, const Item& b) { return a.c[axis] < b.c[axis]; });
    const auto left = static_cast<std::uint32_t>(nodes_.size());
    nodes_.emplace_back();
    nodes_.emplace_back();
    nodes_[t.node].first = left;
    nodes_[t.node].count = 0;
    stack.push_back({left, t.begin, mid});
    stack.push_back({left + 1, mid, t.end});
  }
  for (std::uint32_t i = 0; i < n; ++i) face_[i] = items[i].face;
}

ClosestPoint TriangleBvh::closest(const Vec3& p, std::uint32_t hint_face) const {
  return search(p, hint_face, UINT32_MAX, [](std::uint32_t) { return true; });
}

ClosestPoint TriangleBvh::closest_bounded(const Vec3& p, std::uint32_t near_face) const {
  return search(p, UINT32_MAX, near_face, [](std::uint32_t) { return true; });
}

ClosestPoint TriangleBvh::closest_in_group(const Vec3& p, std::uint32_t hint_face,
                                           const std::vector<std::uint32_t>& group,
                                           std::uint32_t wanted) const {
  return search(p, hint_face, UINT32_MAX, [&](std::uint32_t f) { return group[f] == wanted; });
}

template <typename Accept>
ClosestPoint TriangleBvh::search(const Vec3& p, std::uint32_t hint_face, std::uint32_t near_face,
                                 Accept&& accept) const {
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  if (tri_.empty()) return best;
  double best_sq = std::numeric_limits<double>::infinity();
  std::uint32_t best_tri = 0;
  Vec3 best_bary = Vec3::Zero();
  bool found = false;
  // Squared distance from p to triangle i (leaf order); `bary` gets its nearest point.
  auto distance_sq = [&](std::uint32_t i, Vec3& bary) {
    const Vec3& a = pos_[tri_[i][0]];
    const Vec3& b = pos_[tri_[i][1]];
    const Vec3& c = pos_[tri_[i][2]];
    bary = closest_point_on_triangle(p, a, b, c);
    return (p - (bary[0] * a + bary[1] * b + bary[2] * c)).squaredNorm();
  };
  auto try_triangle = [&](std::uint32_t i) {
    if (!accept(face_[i])) return;
    found = true;
    Vec3 bary;
    const double d = distance_sq(i, bary);
    if (d < best_sq) {
      best_sq = d;
      best_tri = i;
      best_bary = bary;
    }
  };
  if (hint_face < slot_.size()) try_triangle(slot_[hint_face]);
  // A bound from a face near the answer (the answer is at most as far, up to
  // rounding): parts of the tree beyond it hold no face that could win, so
  // skipping them changes nothing else, neither the order of the search nor
  // which of two tied faces it meets first.
  double bound_sq = std::numeric_limits<double>::infinity();
  if (near_face < slot_.size()) {
    Vec3 bary;
    // The rounding scales with the coordinates, the query point's included.
    const double margin = std::max(margin_, std::ldexp(p.cwiseAbs().maxCoeff(), -30));
    const double r = std::sqrt(distance_sq(slot_[near_face], bary)) + margin;
    bound_sq = r * r;
  }
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    const double box_sq = box_distance_sq(p, node.lo, node.hi);
    if (box_sq >= best_sq || box_sq > bound_sq) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) try_triangle(i);
      continue;
    }
    const Node& l = nodes_[node.first];
    const Node& r = nodes_[node.first + 1];
    const double dl = box_distance_sq(p, l.lo, l.hi), dr = box_distance_sq(p, r.lo, r.hi);
    // Push the farther child first so the nearer one is visited next.
    if (top + 2 > 128) continue;  // depth is ~2 log2(F / 4); 128 is never reached
    if (dl < dr) {
      stack[top++] = node.first + 1;
      stack[top++] = node.first;
    } else {
      stack[top++] = node.first;
      stack[top++] = node.first + 1;
    }
  }
  if (!found) return best;
  const Tri& t = tri_[best_tri];
  best.distance = std::sqrt(best_sq);
  best.point = best_bary[0] * pos_[t[0]] + best_bary[1] * pos_[t[1]] + best_bary[2] * pos_[t[2]];
  best.face = face_[best_tri];
  best.barycentric = best_bary;
  if (sign_.empty()) return best;
  // The feature the nearest point lies on picks the pseudo-normal.
  constexpr double kEps = 1e-12;
  const int zeros = (best_bary[0] <= kEps) + (best_bary[1] <= kEps) + (best_bary[2] <= kEps);
  const SignNormals& s = sign_[best_tri];
  Vec3 normal = s.face.cast<double>();
  if (zeros == 2) {
    const int k = best_bary[0] > kEps ? 0 : (best_bary[1] > kEps ? 1 : 2);
    normal = vertex_normal_[t[k]].cast<double>();
  } else if (zeros == 1) {
    const int opposite = best_bary[0] <= kEps ? 0 : (best_bary[1] <= kEps ? 1 : 2);
    normal = s.edge[(opposite + 1) % 3].cast<double>();  // edge from corner k+1 to k+2
  }
  best.sign = (p - best.point).dot(normal) < 0 ? -1.0 : 1.0;
  best.face_sign = (p - best.point).dot(s.face.cast<double>()) < 0 ? -1.0 : 1.0;
  return best;
}

}  // namespace tempomesh
