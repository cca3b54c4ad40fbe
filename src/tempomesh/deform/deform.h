// Non-rigid deformation of a key frame onto a target surface (the paper's
// Section 3.5): an embedded deformation graph (per node a scaled rotation and
// a translation) fitted as rigidly as possible to closest-point
// correspondences by damped Gauss-Newton (Levenberg-Marquardt) rounds with a
// sparse LDLT whose pattern is analysed once, stiff to soft, then a per-vertex
// fine fit so that surface detail matches.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/correspond/correspond.h"
#include "tempomesh/spatial/bvh.h"

#include <memory>
#include <vector>

namespace tempomesh {

/// Options for `KeyFrameDeformer`. Lengths in mesh units.
struct DeformOptions {
  /// Geodesic spacing of the graph nodes; 0: 4 times the key's mean edge length.
  double node_spacing = 0.0;
  /// Nodes that move each vertex. Default 4.
  int nodes_per_vertex = 4;
  /// Regulariser weights, stiff to soft: each level runs until it converges.
  /// Relative to the data term per node. Default {10, 1, 0.1, 0.02}. Warm-started
  /// calls (every one after the first) run the last level only. The last level lets limbs
  /// swing (0.03 before issue 17: fewer error key frames at 0.02 on the sample, the crane
  /// and the horse, tracked from the middle of each group; docs/BENCHMARKS.md).
  std::vector<double> stiffness = {10.0, 1.0, 0.1, 0.02};
  /// Rounds per level at most (each: new pairs, one Gauss-Newton step). Default 40.
  int iterations = 40;
  /// A level stops when a round moves the nodes by less than this fraction of
  /// the node spacing (RMS; rotations counted over one spacing). Default 1e-3.
  double tolerance = 1e-3;
  /// ... or when a round lowers the energy by less than this fraction. Default 1e-3.
  double energy_tolerance = 1e-3;
  /// Warm-started calls start from a constant-velocity prediction of the graph. Default on.
  bool predict = true;
  /// Warm-started calls first move the whole key rigidly onto the target
  /// (trimmed ICP rounds, 0: off). Default 10.
  int rigid_prefit = 10;
  /// Also pair target vertices with their nearest deformed key vertex
  /// (symmetric fitting: keeps the key from sliding along the surface). Default on.
  bool reverse_pairs = true;
  /// Pairs: point-to-plane share of the data term (the rest point-to-point). Default 1
  /// (the reverse pairs and the rigidity term hold the key along the surface).
  double point_to_plane = 1.0;
  /// Graph rounds pair at most this many key vertices, spread over the key's vertex order (and
  /// half as many target vertices back); 0: all of them. The per-vertex fine fit pairs all.
  /// Default 0. Pose fitting uses a few thousand: a graph of hundreds of nodes needs no more.
  std::size_t max_pairs = 0;
  /// Graph rounds rebuild and factorise the normal matrix every this many rounds of a
  /// level (and whenever a step with the old one fails to lower the energy). Default 8:
  /// from frame to frame the pairs change little. Cold starts across a large pose change
  /// move so much per round that the old factorisation's step mostly fails: 1 there.
  int refactor_every = 8;
  /// Per-vertex fine fit after the graph: rounds (0: off) and membrane stiffness
  /// relative to the data term. Defaults 6 and 0.01.
  int fine_iterations = 6;
  double fine_stiffness = 0.01;
  /// Bad-pair rejection. max_distance 0: 3 node spacings; sigma 0: one node spacing.
  CorrespondOptions correspond;
};

/// What one `deform` call did.
struct DeformReport {
  int iterations = 0;        ///< Graph rounds (pairs, Gauss-Newton step) over all levels.
  bool converged = false;    ///< The last level met the tolerance.
  std::size_t pairs = 0;     ///< Correspondences kept in the last round.
  std::size_t rejected = 0;  ///< Pairs rejected in the last round (distance, normal, claims).
  double fit_rms = 0.0;      ///< RMS distance of the kept pairs after the last round.
  std::size_t folded_faces =
      0;  ///< Faces still turned over against the graph after the fine fit's folds were put back.
  double seconds = 0.0;
};

/// Deforms one key frame onto a sequence of targets. Set-up (graph nodes,
/// geodesic weights, the fine fit's factorisation pattern) is done once; each
/// `deform` starts from the previous result (warm start, the paper's Figure 5).
class KeyFrameDeformer {
 public:
  explicit KeyFrameDeformer(const Mesh& key, const DeformOptions& options = {});
  ~KeyFrameDeformer();
  KeyFrameDeformer(const KeyFrameDeformer&) = delete;
  KeyFrameDeformer& operator=(const KeyFrameDeformer&) = delete;

  /// Starts the graph from a rigid or similarity transform (e.g. from `align`).
  void set_transform(const Similarity& s);
  /// Landmark pairs (key vertex -> target point) for the next cold start (the
  /// first `deform` after construction or `set_transform`): for poses too far
  /// apart for closest points, they alone pull the graph through the stiff
  /// levels, then join the closest-point pairs in every level but the last.
  void set_landmarks(const std::vector<std::uint32_t>& key_vertices, const std::vector<Vec3>& targets);
  /// Fits the key to `target` and returns the key's vertices deformed onto it
  /// (same count and order as the key's).
  std::vector<Vec3> deform(const Mesh& target, const TriangleBvh& target_bvh, DeformReport* report = nullptr);
  /// The key's vertices under the current graph alone (no fine fit).
  [[nodiscard]] std::vector<Vec3> graph_positions() const;

  [[nodiscard]] std::size_t node_count() const;
  [[nodiscard]] double node_spacing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
