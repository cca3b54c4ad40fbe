#include "tempomesh/core/geometry.h"

#include "tempomesh/core/topology.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tempomesh {

BoundingBox bounding_box(const Mesh& mesh) {
  BoundingBox box;
  if (mesh.positions.empty()) return box;
  box.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  box.max = -box.min;
  for (const Vec3& p : mesh.positions) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

double surface_area(const Mesh& mesh) {
  double area = 0.0;
  for (const Tri& t : mesh.faces) {
    const Vec3& a = mesh.positions[t[0]];
    area += 0.5 * (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a).norm();
  }
  return area;
}

std::vector<Vec3> face_normals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    const Vec3& a = mesh.positions[t[0]];
    const Vec3 n = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
    const double len = n.norm();
    normals[f] = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
  }
  return normals;
}

std::vector<Vec3> vertex_normals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.positions.size(), Vec3::Zero());
  for (const Tri& t : mesh.faces) {
    const Vec3& a = mesh.positions[t[0]];
    // The unnormalised cross product weighs each face by twice its area.
    const Vec3 n = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
    for (std::uint32_t v : t) normals[v] += n;
  }
  for (Vec3& n : normals) {
    const double len = n.norm();
    if (len > 0.0) n /= len;
  }
  return normals;
}

std::pair<double, double> triangle_cos_range(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  const double lab = ab.norm(), lbc = bc.norm(), lca = ca.norm();
  if (!(lab > 0) || !(lbc > 0) || !(lca > 0)) {
    // A zero side: that corner's angle is 0; the largest angle is read from the two others.
    return {1.0, -1.0};
  }
  const double ca_ = -ab.dot(ca) / (lab * lca), cb = -bc.dot(ab) / (lbc * lab),
               cc = -ca.dot(bc) / (lca * lbc);
  return {std::clamp(std::max({ca_, cb, cc}), -1.0, 1.0), std::clamp(std::min({ca_, cb, cc}), -1.0, 1.0)};
}

std::pair<double, double> triangle_angle_range(const Vec3& a, const Vec3& b, const Vec3& c) {
  const auto [smallest, largest] = triangle_cos_range(a, b, c);
  return {std::acos(smallest), std::acos(largest)};
}

EdgeStats edge_stats(const Mesh& mesh) {
  EdgeStats stats;
  const std::vector<Edge> edges = unique_edges(mesh);
  if (edges.empty()) return stats;
  stats.count = edges.size();
  stats.min = std::numeric_limits<double>::infinity();
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const Edge& e : edges) {
    const double len = (mesh.positions[e.v0] - mesh.positions[e.v1]).norm();
    stats.min = std::min(stats.min, len);
    stats.max = std::max(stats.max, len);
    sum += len;
    sum_sq += len * len;
  }
  const double n = static_cast<double>(edges.size());
  stats.mean = sum / n;
  stats.stddev = std::sqrt(std::max(0.0, sum_sq / n - stats.mean * stats.mean));
  return stats;
}

const char* guess_units(double d) {
  if (d >= 0.1 && d <= 5.0) return "m";
  if (d > 10.0 && d <= 500.0) return "cm";
  if (d > 500.0 && d <= 5000.0) return "mm";
  return "unknown";
}

}  // namespace tempomesh
