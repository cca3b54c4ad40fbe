#include "tempomesh/eval/bvh.h"

#include "tempomesh/core/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace tempomesh {
namespace {

constexpr std::uint32_t kLeafSize = 4;

double box_distance_sq(const Vec3& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Vec3 d = (lo - p).cwiseMax(Vec3::Zero()).cwiseMax(p - hi);
  return d.squaredNorm();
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

TriangleBvh::TriangleBvh(const Mesh& mesh) {
  const std::size_t nf = mesh.faces.size();
  // Pseudo-normals (angle-weighted at vertices, summed face normals on edges).
  const std::vector<Vec3> fn = face_normals(mesh);
  std::vector<Vec3> vn(mesh.positions.size(), Vec3::Zero());
  // Edge pseudo-normals: half-edges sorted by their undirected edge, face normals summed per edge.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> half(3 * nf);  // (edge key, 3 f + k)
  for (std::size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = mesh.positions[t[k]];
      const Vec3 e1 = mesh.positions[t[(k + 1) % 3]] - p, e2 = mesh.positions[t[(k + 2) % 3]] - p;
      const double n1 = e1.norm(), n2 = e2.norm();
      const double angle = n1 > 0 && n2 > 0 ? std::acos(std::clamp(e1.dot(e2) / (n1 * n2), -1.0, 1.0)) : 0.0;
      vn[t[k]] += angle * fn[f];
      const std::uint64_t a = t[k], b = t[(k + 1) % 3];
      half[3 * f + static_cast<std::size_t>(k)] = {(std::min(a, b) << 32) | std::max(a, b), static_cast<std::uint32_t>(3 * f + static_cast<std::size_t>(k))};
    }
  }
  std::sort(half.begin(), half.end());
  std::vector<Vec3> en(3 * nf);  // per half-edge: the pseudo-normal of its edge
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    Vec3 sum = Vec3::Zero();
    for (; j < half.size() && half[j].first == half[i].first; ++j) sum += fn[half[j].second / 3];
    for (std::size_t k = i; k < j; ++k) en[half[k].second] = sum;
    i = j;
  }
  std::vector<std::uint32_t> order(nf);
  std::iota(order.begin(), order.end(), 0u);
  std::vector<Vec3> centroids(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.faces[f];
    centroids[f] = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0;
  }
  face_ = std::move(order);
  nodes_.reserve(2 * nf / kLeafSize + 2);
  nodes_.emplace_back();
  if (nf > 0) build(0, static_cast<std::uint32_t>(nf), centroids);
  tris_.resize(nf);
  face_normal_.resize(nf);
  vertex_normal_.resize(nf);
  edge_normal_.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    const std::uint32_t f = face_[i];
    const Tri& t = mesh.faces[f];
    tris_[i] = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
    face_normal_[i] = fn[f];
    for (int k = 0; k < 3; ++k) {
      vertex_normal_[i][k] = vn[t[k]];
      edge_normal_[i][k] = en[3 * f + static_cast<std::size_t>(k)];
    }
  }
  // Node boxes, bottom-up over the (now ordered) triangles.
  for (std::size_t n = nodes_.size(); n-- > 0;) {
    Node& node = nodes_[n];
    if (node.count > 0) {
      node.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
      node.hi = -node.lo;
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        for (const Vec3* v : {&tris_[i].a, &tris_[i].b, &tris_[i].c}) {
          node.lo = node.lo.cwiseMin(*v);
          node.hi = node.hi.cwiseMax(*v);
        }
      }
    } else if (nf > 0) {
      node.lo = nodes_[node.first].lo.cwiseMin(nodes_[node.first + 1].lo);
      node.hi = nodes_[node.first].hi.cwiseMax(nodes_[node.first + 1].hi);
    }
  }
}

std::uint32_t TriangleBvh::build(std::uint32_t begin, std::uint32_t end, std::vector<Vec3>& centroids) {
  // Iterative to keep the stack flat on large meshes; node 0 is the root.
  struct Task {
    std::uint32_t node, begin, end;
  };
  std::vector<Task> stack = {{0, begin, end}};
  while (!stack.empty()) {
    const Task t = stack.back();
    stack.pop_back();
    if (t.end - t.begin <= kLeafSize) {
      nodes_[t.node].first = t.begin;
      nodes_[t.node].count = t.end - t.begin;
      continue;
    }
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (std::uint32_t i = t.begin; i < t.end; ++i) {
      lo = lo.cwiseMin(centroids[face_[i]]);
      hi = hi.cwiseMax(centroids[face_[i]]);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const std::uint32_t mid = t.begin + (t.end - t.begin) / 2;
    std::nth_element(face_.begin() + t.begin, face_.begin() + mid, face_.begin() + t.end,
                     [&](std::uint32_t a, std::uint32_t b) { return centroids[a][axis] < centroids[b][axis]; });
    const auto left = static_cast<std::uint32_t>(nodes_.size());
    nodes_.emplace_back();
    nodes_.emplace_back();
    nodes_[t.node].first = left;
    nodes_[t.node].count = 0;
    stack.push_back({left, t.begin, mid});
    stack.push_back({left + 1, mid, t.end});
  }
  return 0;
}

ClosestPoint TriangleBvh::closest(const Vec3& p) const {
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  if (tris_.empty()) return best;
  double best_sq = std::numeric_limits<double>::infinity();
  std::uint32_t best_tri = 0;
  Vec3 best_bary = Vec3::Zero();
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (box_distance_sq(p, node.lo, node.hi) >= best_sq) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const Triangle& t = tris_[i];
        const Vec3 bary = closest_point_on_triangle(p, t.a, t.b, t.c);
        const Vec3 q = bary[0] * t.a + bary[1] * t.b + bary[2] * t.c;
        const double d = (p - q).squaredNorm();
        if (d < best_sq) {
          best_sq = d;
          best_tri = i;
          best_bary = bary;
        }
      }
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
  const Triangle& t = tris_[best_tri];
  best.distance = std::sqrt(best_sq);
  best.point = best_bary[0] * t.a + best_bary[1] * t.b + best_bary[2] * t.c;
  best.face = face_[best_tri];
  best.barycentric = best_bary;
  // The feature the nearest point lies on picks the pseudo-normal.
  constexpr double kEps = 1e-12;
  const int zeros = (best_bary[0] <= kEps) + (best_bary[1] <= kEps) + (best_bary[2] <= kEps);
  Vec3 normal = face_normal_[best_tri];
  if (zeros == 2) {
    const int k = best_bary[0] > kEps ? 0 : (best_bary[1] > kEps ? 1 : 2);
    normal = vertex_normal_[best_tri][k];
  } else if (zeros == 1) {
    const int opposite = best_bary[0] <= kEps ? 0 : (best_bary[1] <= kEps ? 1 : 2);
    normal = edge_normal_[best_tri][(opposite + 1) % 3];  // edge from corner k+1 to k+2
  }
  best.sign = (p - best.point).dot(normal) < 0 ? -1.0 : 1.0;
  best.face_sign = (p - best.point).dot(face_normal_[best_tri]) < 0 ? -1.0 : 1.0;
  return best;
}

}  // namespace tempomesh
