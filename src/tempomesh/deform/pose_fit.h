// Deformation across a large pose change (no previous frame to start from,
// e.g. TOSCA cat0 -> cat6, or a key frame re-entering after a lost track):
// geodesic extremities of both meshes are matched, the best matchings each
// give a rigid start and landmark pairs for a coarse graph, a finer graph
// then refines the result, and the candidate closest to the target wins.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/correspond/landmarks.h"
#include "tempomesh/deform/deform.h"

#include <vector>

namespace tempomesh {

/// Options for `fit_pose`.
struct PoseFitOptions {
  /// Geodesic extremities on the key and on the target (more on the target: the
  /// farthest-point order of two poses differs). Defaults 7 and 9.
  std::size_t key_landmarks = 7;
  std::size_t target_landmarks = 9;
  /// Landmark matchings tried, best first (a mirror image costs about as much
  /// as the right one on a bilaterally symmetric body). Default 2.
  std::size_t candidates = 2;
  /// Graph nodes of the coarse fit (landmarks, then closest points) and of the
  /// refinement (closest points from the coarse result). Defaults 80 and 600,
  /// at most as many as leave 4 and 2 mean edge lengths between nodes.
  std::size_t coarse_nodes = 80;
  std::size_t fine_nodes = 600;
  /// Rounds per stiffness level at most, coarse and fine (`DeformOptions::iterations`).
  /// Defaults 15 and 10: the levels that run longer gain little (TOSCA cat0_5k -> cat6_5k:
  /// 40 and 40 rounds, 8.4 s, C2M std 0.110; 15 and 10, see docs/BENCHMARKS.md).
  int coarse_rounds = 15;
  int fine_rounds = 10;
  /// Key vertices the coarse fit pairs per round (`DeformOptions::max_pairs`). Default 3000.
  std::size_t coarse_pairs = 3000;
};

/// What `fit_pose` found.
struct PoseFit {
  std::vector<Vec3> positions;  ///< The key's vertices on the target (the key's count and order).
  LandmarkMatch landmarks;      ///< The matching that won.
  std::size_t candidate = 0;    ///< Its rank among the matchings tried.
  /// Symmetric mean distance between the deformed key and the target (vertices
  /// of each to the other's surface): what picked the winner.
  double distance = 0.0;
  DeformReport coarse, fine;  ///< The winner's two fits.
  double seconds = 0.0;       ///< All candidates.
};

/// Fits `key` onto `target` in a pose far from it. Throws MeshError on empty
/// meshes or too few vertices for the landmarks.
PoseFit fit_pose(const Mesh& key, const Mesh& target, const PoseFitOptions& options = {});

}  // namespace tempomesh
