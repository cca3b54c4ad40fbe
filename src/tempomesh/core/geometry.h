// Measures of a mesh's geometry: extent, area, normals, edge lengths.
#pragma once

#include "tempomesh/core/mesh.h"

#include <utility>
#include <vector>

namespace tempomesh {

/// Axis-aligned bounding box of a point set.
struct BoundingBox {
  Vec3 min = Vec3::Constant(0.0);
  Vec3 max = Vec3::Constant(0.0);
  [[nodiscard]] Vec3 extent() const { return max - min; }
  [[nodiscard]] Vec3 center() const { return 0.5 * (min + max); }
  [[nodiscard]] double diagonal() const { return extent().norm(); }
};

/// Bounding box of the mesh's positions (zero box when there are none).
BoundingBox bounding_box(const Mesh& mesh);

/// Total area of the triangles, in squared file units.
double surface_area(const Mesh& mesh);

/// Unit normal of each face (zero vector for a degenerate face); #F entries.
std::vector<Vec3> face_normals(const Mesh& mesh);

/// Area-weighted unit normal of each vertex (zero for unreferenced vertices); #V entries.
std::vector<Vec3> vertex_normals(const Mesh& mesh);

/// Cosines of the smallest and of the largest angle of triangle (a, b, c)
/// (the first is the larger cosine); a zero-length side counts as a zero
/// angle (cosine 1). Cheaper than the angles when only comparisons are needed.
std::pair<double, double> triangle_cos_range(const Vec3& a, const Vec3& b, const Vec3& c);
/// Smallest and largest interior angle of triangle (a, b, c), radians (a zero-length side gives 0 and pi).
std::pair<double, double> triangle_angle_range(const Vec3& a, const Vec3& b, const Vec3& c);

/// Length statistics over the mesh's unique undirected edges, in file units.
struct EdgeStats {
  std::size_t count = 0;
  double min = 0.0;
  double max = 0.0;
  double mean = 0.0;
  double stddev = 0.0;
};
EdgeStats edge_stats(const Mesh& mesh);

/// Guess of the length unit from the bounding-box diagonal, assuming a subject
/// between a cat and a person (0.2–3 m): "m" for 0.1–5, "cm" for 10–500,
/// "mm" for 500–5000, otherwise "unknown". Only a guess: say so to the user.
const char* guess_units(double bbox_diagonal);

}  // namespace tempomesh
