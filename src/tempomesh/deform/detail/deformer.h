// The state of a KeyFrameDeformer and the parts of its fit, one file each:
// the deformation graph and its set-up (graph.cpp), the Gauss-Newton
// assembly and solve on the node transforms (gauss_newton.cpp), the
// per-vertex fine fit with its fold repair (fine_fit.cpp); deform.cpp runs
// them (the stiff-to-soft schedule, pairs, warm starts). Private to the deform
// stage (not installed).
#pragma once

#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/deform/deform.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace tempomesh {

using SparseMatrix = Eigen::SparseMatrix<double>;

struct KeyFrameDeformer::Impl {
  DeformOptions o;
  Mesh key;
  std::vector<Vec3> key_normals;
  double spacing = 0.0;
  int k = 4;
  // Graph nodes and their state: a point x near node j goes to R_j (x - g_j) + g_j + t_j.
  std::vector<Vec3> g;
  std::vector<Eigen::Matrix3d> R;
  std::vector<Vec3> t;
  std::vector<std::vector<std::uint32_t>> neighbours;  // node graph
  // Per vertex: k nodes and weights (weights sum to 1); per node, the vertices it moves.
  std::vector<std::uint32_t> node_of;
  std::vector<double> weight_of;
  std::vector<std::uint32_t> vertex_first, vertex_list;
  std::vector<double> vertex_weight;
  // Gauss-Newton: per node P unknowns (rotation increment, log scale, translation); the
  // normal matrix's lower triangle in P x P blocks with a fixed pattern: block j is
  // node j's diagonal block, block m + e the e-th node pair (j, l) with j > l.
  static constexpr int P = 7;
  /// Node j's first unknown in the system.
  static Eigen::Index unknown(std::uint32_t node) { return Eigen::Index{P} * node; }
  std::vector<double> scale;  // per node: R = scale * rotation
  Eigen::VectorXd rhs;
  std::vector<double> diag;
  // Landmark pairs for the next cold start: key vertex and target point.
  std::vector<std::uint32_t> landmark_vertex;
  std::vector<Vec3> landmark_target;
  double last_gain = 0.0;
  double base_scale = 1.0;  // of the start (set_transform): node scales stay within [1/2, 2] of it
  SparseMatrix H;
  Eigen::SimplicialLDLT<SparseMatrix> node_solver;
  std::vector<std::uint32_t> block_slot;  // per block and column: index into H's values of its first row
  std::vector<std::uint32_t> edge_first;  // per node: its first entry in the flattened neighbour lists
  std::vector<std::uint32_t> edge_block;  // per flattened neighbour entry (j, l): the block of (max, min)
  std::vector<std::uint32_t>
      data_block;  // per vertex, k x k: the block of (node a, node b), node a >= node b
  std::vector<std::uint32_t> fine_diag_slot;  // per vertex: the Laplacian's (v, v)
  bool warm = false;                          // a deform call has run since the graph was set
  std::vector<Vec3> prev_t;                   // node translations one frame earlier (for the prediction)
  // Fine fit: vertex Laplacian pattern.
  SparseMatrix laplacian;
  Eigen::SimplicialLDLT<SparseMatrix> fine_solver;
  bool fine_analyzed = false;

  // --- the graph (graph.cpp) ----------------------------------------------
  /// Samples the nodes, weighs them to the vertices, and lays out the
  /// patterns of the normal matrix and the fine fit's Laplacian.
  void build();
  /// build()'s steps: each vertex's nodes and weights from its candidates (per vertex k + 1
  /// slots of (geodesic distance, node), nearest first), the node graph and each node's
  /// vertices; the normal matrix's pattern; the fine fit's Laplacian over the key's edges.
  void weigh(const std::vector<std::pair<double, std::uint32_t>>& candidates);
  void lay_out_system();
  void lay_out_fine_fit(const VertexAdjacency& adj);

  [[nodiscard]] Vec3 deformed(std::uint32_t v) const {
    Vec3 x = Vec3::Zero();
    const Vec3& p = key.positions[v];
    for (int i = 0; i < k; ++i) {
      const std::size_t s = v * static_cast<std::size_t>(k) + static_cast<std::size_t>(i);
      const double w = weight_of[s];
      if (w == 0) continue;
      const std::uint32_t j = node_of[s];
      x += w * (R[j] * (p - g[j]) + g[j] + t[j]);
    }
    return x;
  }
  [[nodiscard]] Vec3 deformed_normal(std::uint32_t v) const {
    Vec3 nn = Vec3::Zero();
    for (int i = 0; i < k; ++i) {
      const std::size_t s = v * static_cast<std::size_t>(k) + static_cast<std::size_t>(i);
      nn += weight_of[s] * (R[node_of[s]] * key_normals[v]);
    }
    const double l = nn.norm();
    return l > 0 ? Vec3(nn / l) : key_normals[v];
  }
  [[nodiscard]] bool moves(std::uint32_t v) const { return weight_of[v * static_cast<std::size_t>(k)] > 0; }

  /// The key's vertices under the current graph.
  [[nodiscard]] std::vector<Vec3> positions() const;
  /// A frame's start (deform.cpp): after a frame, the nodes' constant-velocity prediction
  /// (`predict`) and the whole key's rigid pre-fit onto the target (`rigid_prefit`).
  void warm_start(const TriangleBvh& target_bvh);
  /// The pair rejection options, with the defaults scaled to the node spacing.
  [[nodiscard]] CorrespondOptions pair_options() const;
  /// Index of node l in node j's neighbour list (flattened).
  [[nodiscard]] std::uint32_t edge_index(std::uint32_t j, std::uint32_t l) const {
    const auto& nb = neighbours[j];
    return edge_first[j] + static_cast<std::uint32_t>(std::lower_bound(nb.begin(), nb.end(), l) - nb.begin());
  }

  // --- Gauss-Newton on the node transforms (gauss_newton.cpp) ----------------
  /// The energy the Gauss-Newton step lowers, for fixed pairs: data (point-to-plane
  /// and point-to-point shares) plus lambda times the graph's rigidity.
  [[nodiscard]] double energy(const Correspondences& pairs, double lambda) const;

  /// The Gauss-Newton system at the current state for fixed pairs: the
  /// gradient side `rhs` (-J^T r) and, with `matrix`, the normal matrix J^T J
  /// into H's lower triangle (its diagonal kept in `diag`).
  void assemble(const Correspondences& pairs, double lambda, bool matrix);

  /// Factorises H with its diagonal raised by `damping` (Levenberg-Marquardt).
  void factorize(double damping, double lambda);

  /// One damped Gauss-Newton (Levenberg-Marquardt) step on the node
  /// rotations, scales and translations for fixed pairs; returns how far the
  /// nodes moved (RMS, rotations counted over one node spacing). With `fresh`
  /// false the last factorisation is reused (the pairs and rotations change
  /// little from round to round), and rebuilt only if its step does not
  /// lower the energy.
  double gauss_newton_step(const Correspondences& pairs, double lambda, double& damping, bool fresh);

  /// Where each paired vertex should go: its partner, slid along the target's
  /// tangent plane by the point-to-plane share (the plane term as a moving target).
  Vec3 goal(const Vec3& x, const Vec3& q, const Vec3& n) const {
    const Vec3 d = q - x;
    return x + o.point_to_plane * n * n.dot(d) + (1.0 - o.point_to_plane) * d;
  }

  // --- fine fit (fine_fit.cpp) -------------------------------------------------
  /// Pairs of the given positions and normals with the target (what deform() passes).
  using PairUp =
      std::function<const Correspondences&(const std::vector<Vec3>& at, const std::vector<Vec3>& normals)>;
  /// Per-vertex positions pulled to their pairs from the graph's positions
  /// `graph`, held to the graph's shape by a membrane; then faces the fit
  /// turned over against the graph are filled in again, or put back to the
  /// graph's positions. `x` comes in as the graph's positions and leaves as
  /// the result; `nx` receives the deformed normals. Returns the faces still
  /// folded (0: when any remain, `x` is the graph's positions).
  std::size_t fine_fit(const std::vector<Vec3>& graph, std::vector<Vec3>& x, std::vector<Vec3>& nx,
                       const PairUp& pair_up);
};

/// Where entry (r, c) of a compressed column-major matrix is stored (it must be in the pattern).
std::uint32_t value_slot(const SparseMatrix& A, std::uint32_t r, std::uint32_t c);

}  // namespace tempomesh
