// Deformation across a large pose change (no previous frame to start from,
// e.g. TOSCA cat0 -> cat6, or a key frame re-entering after a lost track):
// geodesic extremities of both meshes are matched, the best matchings each
// give a rigid start and landmark pairs for a coarse graph (the candidates are
// fitted side by side), and a finer graph refines the one closest to the target.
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
  /// as the right one on a bilaterally symmetric body), each with a coarse fit;
  /// the one closest to the target is refined. Default 2.
  std::size_t candidates = 2;
  /// Graph nodes of the coarse fit (landmarks, then closest points) and of the
  /// refinement (closest points from the coarse result). Defaults 80 and 600,
  /// at most as many as leave 4 and 2 mean edge lengths between nodes.
  std::size_t coarse_nodes = 80;
  std::size_t fine_nodes = 600;
  /// Rounds per stiffness level at most, coarse and fine (`DeformOptions::iterations`).
  /// Defaults 8 and 5 (issue 17: 15 and 10 before; 40 and 40 before that). The levels that
  /// run longer gain nothing measurable (docs/BENCHMARKS.md, "Large poses").
  int coarse_rounds = 8;
  int fine_rounds = 5;
  /// Rounds of the per-vertex fit after the fine graph (`DeformOptions::fine_iterations`).
  /// Default 2 (6 gave the same C2M std on TOSCA cat0_5k -> cat6_5k).
  int vertex_rounds = 2;
  /// Key vertices the coarse fit pairs per round (`DeformOptions::max_pairs`). Default 3000.
  std::size_t coarse_pairs = 3000;
  /// ... and the fine graph (0: all). Default 0.
  std::size_t fine_pairs = 0;
};

/// What `fit_pose` found.
struct PoseFit {
  std::vector<Vec3> positions;  ///< The key's vertices on the target (the key's count and order).
  LandmarkMatch landmarks;      ///< The matching that won.
  std::size_t candidate = 0;    ///< Its rank among the matchings tried.
  /// Symmetric mean distance between the deformed key and the target (vertices
  /// of each to the other's surface), after the refinement. The same distance
  /// after the coarse fits picked the winner.
  double distance = 0.0;
  DeformReport coarse, fine;  ///< The winner's two fits.
  double seconds = 0.0;       ///< All candidates.
};

/// Fits `key` onto `target` in a pose far from it. Throws MeshError on empty
/// meshes or too few vertices for the landmarks.
PoseFit fit_pose(const Mesh& key, const Mesh& target, const PoseFitOptions& options = {});

}  // namespace tempomesh
