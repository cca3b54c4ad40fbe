// Intrinsic landmarks for poses far apart (the paper's six extreme points,
// taken along the surface instead of along axes): geodesic extremities
// (limb tips, tail, head) found by farthest-point sampling on edge-graph
// distances, and their matching between two poses by how well the pairwise
// geodesic distances agree, which bending does not change.
#pragma once

#include "tempomesh/core/mesh.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace tempomesh {

/// Shortest-path distances along the edges from `source` to every vertex
/// (infinity where unreachable): Dijkstra, O(E log V).
std::vector<double> edge_graph_distances(const Mesh& mesh, std::uint32_t source);

/// Geodesic extremities of a mesh.
struct GeodesicLandmarks {
  std::vector<std::uint32_t>
      vertex;                ///< Farthest-point order: each the vertex farthest from the ones before.
  Eigen::MatrixXd distance;  ///< Pairwise edge-graph distances between them.
};

/// `count` extremities of the mesh's largest component (by vertices): the first
/// is the vertex farthest from the component's first vertex, each next one the
/// vertex farthest from all chosen so far. Throws MeshError on a mesh without edges.
GeodesicLandmarks geodesic_extremities(const Mesh& mesh, std::size_t count);

/// One way of pairing landmarks of two poses.
struct LandmarkMatch {
  std::vector<std::uint32_t> source;  ///< Vertices of the first mesh ...
  std::vector<std::uint32_t> target;  ///< ... and their partners on the second.
  double cost = 0.0;  ///< Mean relative disagreement of the pairwise distances (0: isometric).
};

/// Injective assignments of `a`'s landmarks to `b`'s (b may have more), best
/// first: the cost of an assignment is the mean over landmark pairs (i, j) of
/// |d_a(i, j) - d_b(i', j')| / (d_a + d_b). Exhaustive search (at most 8 landmarks
/// in `a`, 10 in `b`). Returns up to `keep` assignments. Bilateral symmetry makes
/// mirrored assignments cost about the same: callers try the first few.
std::vector<LandmarkMatch> match_landmarks(const GeodesicLandmarks& a, const GeodesicLandmarks& b,
                                           std::size_t keep);

}  // namespace tempomesh
