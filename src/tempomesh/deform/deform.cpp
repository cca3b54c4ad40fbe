#include "tempomesh/deform/deform.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/spatial/point_tree.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

namespace tempomesh {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

/// Where entry (r, c) of a compressed column-major matrix is stored (it must be in the pattern).
std::uint32_t value_slot(const SparseMatrix& A, std::uint32_t r, std::uint32_t c) {
  const auto* inner = A.innerIndexPtr();
  const auto* it =
      std::lower_bound(inner + A.outerIndexPtr()[c], inner + A.outerIndexPtr()[c + 1], static_cast<int>(r));
  return static_cast<std::uint32_t>(it - inner);
}

Eigen::Matrix3d skew(const Vec3& u) {
  Eigen::Matrix3d s;
  s << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return s;
}

}  // namespace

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

  void build() {
    const std::size_t n = key.positions.size();
    if (n == 0 || key.faces.empty()) throw MeshError("deform: the key frame is empty");
    k = std::clamp(o.nodes_per_vertex, 1, 8);
    const EdgeStats es = edge_stats(key);
    spacing = o.node_spacing > 0 ? o.node_spacing : 4.0 * es.mean;
    if (!(spacing > 0)) throw MeshError("deform: the key frame has no extent");
    key_normals = vertex_normals(key);
    const VertexAdjacency adj = vertex_adjacency(key);
    // Nodes: greedy geodesic sampling, a vertex becomes a node when no node is within `spacing`.
    std::vector<double> near(n, std::numeric_limits<double>::infinity());
    using Item = std::pair<double, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    std::vector<double> best(n, std::numeric_limits<double>::infinity());
    auto grow = [&](std::uint32_t src, double radius, auto&& visit) {
      // Dijkstra from src up to radius; visit(v, d) for every vertex reached (once, at its distance).
      std::vector<std::pair<std::uint32_t, double>> seen;
      queue.push({0.0, src});
      best[src] = 0.0;
      seen.emplace_back(src, 0.0);
      while (!queue.empty()) {
        const auto [d, v] = queue.top();
        queue.pop();
        if (d > best[v]) continue;
        visit(v, d);
        for (std::uint32_t e = adj.first[v]; e < adj.first[v + 1]; ++e) {
          const std::uint32_t w = adj.next[e];
          const double nd = d + adj.length[e];
          if (nd <= radius && nd < best[w]) {
            if (!std::isfinite(best[w])) seen.emplace_back(w, nd);
            best[w] = nd;
            queue.push({nd, w});
          }
        }
      }
      for (const auto& s : seen) best[s.first] = std::numeric_limits<double>::infinity();
    };
    std::vector<std::uint32_t> node_vertex;
    for (std::uint32_t v = 0; v < n; ++v) {
      if (near[v] <= spacing || adj.first[v] == adj.first[v + 1]) continue;  // covered, or isolated
      node_vertex.push_back(v);
      grow(v, spacing, [&](std::uint32_t w, double d) { near[w] = std::min(near[w], d); });
    }
    const std::size_t m = node_vertex.size();
    g.resize(m);
    for (std::size_t j = 0; j < m; ++j) g[j] = key.positions[node_vertex[j]];
    // Weights: the k geodesically nearest nodes within 2 spacings (Sumner et al.: (1 - d / d_max)^2,
    // d_max the distance to the (k+1)-th).
    const auto slots = static_cast<std::size_t>(k + 1);
    std::vector<std::pair<double, std::uint32_t>> cand(n * slots,
                                                       {std::numeric_limits<double>::infinity(), 0});
    for (std::uint32_t j = 0; j < m; ++j) {
      grow(node_vertex[j], 2.0 * spacing, [&](std::uint32_t w, double d) {
        auto* c = &cand[w * slots];
        if (d >= c[slots - 1].first) return;
        std::size_t i = slots - 1;
        while (i > 0 && c[i - 1].first > d) {
          c[i] = c[i - 1];
          --i;
        }
        c[i] = {d, j};
      });
    }
    node_of.assign(n * static_cast<std::size_t>(k), 0);
    weight_of.assign(n * static_cast<std::size_t>(k), 0.0);
    std::vector<std::vector<std::uint32_t>> nb(m);
    for (std::uint32_t v = 0; v < n; ++v) {
      const auto* c = &cand[v * slots];
      if (!std::isfinite(c[0].first)) continue;  // an isolated vertex: no node, it stays where it is
      const double dmax = std::isfinite(c[k].first) ? c[k].first : 2.0 * spacing;
      double sum = 0.0;
      for (int i = 0; i < k; ++i) {
        if (!std::isfinite(c[i].first)) break;
        const double w = std::pow(std::max(0.0, 1.0 - c[i].first / (dmax + 1e-300)), 2.0) + 1e-12;
        node_of[v * static_cast<std::size_t>(k) + static_cast<std::size_t>(i)] = c[i].second;
        weight_of[v * static_cast<std::size_t>(k) + static_cast<std::size_t>(i)] = w;
        sum += w;
      }
      for (int i = 0; i < k; ++i)
        weight_of[v * static_cast<std::size_t>(k) + static_cast<std::size_t>(i)] /= sum;
      for (int a = 0; a < k && std::isfinite(c[a].first); ++a)
        for (int b = a + 1; b < k && std::isfinite(c[b].first); ++b) {
          nb[c[a].second].push_back(c[b].second);
          nb[c[b].second].push_back(c[a].second);
        }
    }
    for (auto& l : nb) {
      std::sort(l.begin(), l.end());
      l.erase(std::unique(l.begin(), l.end()), l.end());
    }
    neighbours = std::move(nb);
    vertex_first.assign(m + 1, 0);
    for (std::size_t s2 = 0; s2 < node_of.size(); ++s2) {
      if (weight_of[s2] > 0) ++vertex_first[node_of[s2] + 1];
    }
    for (std::size_t j = 0; j < m; ++j) vertex_first[j + 1] += vertex_first[j];
    vertex_list.resize(vertex_first.back());
    vertex_weight.resize(vertex_first.back());
    {
      std::vector<std::uint32_t> fill(vertex_first.begin(), vertex_first.end() - 1);
      for (std::size_t s2 = 0; s2 < node_of.size(); ++s2) {
        if (weight_of[s2] <= 0) continue;
        const std::uint32_t at = fill[node_of[s2]]++;
        vertex_list[at] = static_cast<std::uint32_t>(s2 / static_cast<std::size_t>(k));
        vertex_weight[at] = weight_of[s2];
      }
    }
    R.assign(m, Eigen::Matrix3d::Identity());
    t.assign(m, Vec3::Zero());
    scale.assign(m, 1.0);
    // The normal matrix's pattern: node blocks plus graph edges (co-influence covers the data term).
    edge_first.assign(m + 1, 0);
    for (std::uint32_t j = 0; j < m; ++j)
      edge_first[j + 1] = edge_first[j] + static_cast<std::uint32_t>(neighbours[j].size());
    std::vector<std::pair<std::uint32_t, std::uint32_t>> blocks;  // (row node, column node), row >= column
    for (std::uint32_t j = 0; j < m; ++j) blocks.emplace_back(j, j);
    edge_block.assign(edge_first.back(), 0);
    for (std::uint32_t j = 0; j < m; ++j)
      for (std::uint32_t e = edge_first[j]; e < edge_first[j + 1]; ++e) {
        const std::uint32_t l = neighbours[j][e - edge_first[j]];
        if (j > l) {
          edge_block[e] = static_cast<std::uint32_t>(blocks.size());
          blocks.emplace_back(j, l);
        }
      }
    for (std::uint32_t j = 0; j < m; ++j)
      for (std::uint32_t e = edge_first[j]; e < edge_first[j + 1]; ++e) {
        const std::uint32_t l = neighbours[j][e - edge_first[j]];
        if (j < l) edge_block[e] = edge_block[edge_index(l, j)];
      }
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(blocks.size() * P * P);
    for (const auto& [r, c] : blocks)
      for (int a = 0; a < P; ++a)
        for (int b = 0; b < P; ++b)
          trip.emplace_back(P * r + static_cast<std::uint32_t>(a), P * c + static_cast<std::uint32_t>(b),
                            0.0);
    H.resize(static_cast<Eigen::Index>(P * m), static_cast<Eigen::Index>(P * m));
    H.setFromTriplets(trip.begin(), trip.end());
    H.makeCompressed();
    node_solver.analyzePattern(H);
    block_slot.resize(blocks.size() * P);
    for (std::size_t bl = 0; bl < blocks.size(); ++bl)
      for (std::uint32_t b = 0; b < P; ++b)
        block_slot[bl * P + b] = value_slot(H, P * blocks[bl].first, P * blocks[bl].second + b);
    data_block.assign(n * static_cast<std::size_t>(k) * static_cast<std::size_t>(k), 0);
    for (std::uint32_t v = 0; v < n; ++v)
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) {
          const std::size_t sa = v * static_cast<std::size_t>(k) + static_cast<std::size_t>(a);
          const std::size_t sb = v * static_cast<std::size_t>(k) + static_cast<std::size_t>(b);
          if (weight_of[sa] == 0 || weight_of[sb] == 0 || node_of[sa] < node_of[sb]) continue;
          data_block[sa * static_cast<std::size_t>(k) + static_cast<std::size_t>(b)] =
              node_of[sa] == node_of[sb] ? node_of[sa] : edge_block[edge_index(node_of[sa], node_of[sb])];
        }
    // Fine fit: uniform Laplacian over the key's edges.
    std::vector<Eigen::Triplet<double>> lt;
    for (std::uint32_t v = 0; v < n; ++v) {
      const auto deg = static_cast<double>(adj.first[v + 1] - adj.first[v]);
      lt.emplace_back(v, v, deg);
      for (std::uint32_t e = adj.first[v]; e < adj.first[v + 1]; ++e) lt.emplace_back(v, adj.next[e], -1.0);
    }
    laplacian.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    laplacian.setFromTriplets(lt.begin(), lt.end());
    laplacian.makeCompressed();
    fine_diag_slot.resize(n);
    for (std::uint32_t v = 0; v < n; ++v) fine_diag_slot[v] = value_slot(laplacian, v, v);
  }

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

  std::vector<Vec3> positions() const {
    std::vector<Vec3> x(key.positions.size());
    parallel_for(x.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t v = b; v < e; ++v)
        x[v] =
            moves(static_cast<std::uint32_t>(v)) ? deformed(static_cast<std::uint32_t>(v)) : key.positions[v];
    });
    return x;
  }

  CorrespondOptions pair_options() const {
    CorrespondOptions c = o.correspond;
    if (!(c.max_distance > 0)) c.max_distance = 3.0 * spacing;
    if (!(c.sigma > 0)) c.sigma = spacing;
    return c;
  }

  /// Index of node l in node j's neighbour list (flattened).
  [[nodiscard]] std::uint32_t edge_index(std::uint32_t j, std::uint32_t l) const {
    const auto& nb = neighbours[j];
    return edge_first[j] + static_cast<std::uint32_t>(std::lower_bound(nb.begin(), nb.end(), l) - nb.begin());
  }

  /// The energy the Gauss-Newton step lowers, for fixed pairs: data (point-to-plane
  /// and point-to-point shares) plus lambda times the graph's rigidity.
  [[nodiscard]] double energy(const Correspondences& pairs, double lambda) const {
    std::vector<double> part(pairs.size(), 0.0);
    const double alpha = o.point_to_plane;
    parallel_for(pairs.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const std::uint32_t v = pairs.source[i];
        if (!moves(v)) continue;
        const Vec3 r = deformed(v) - pairs.target[i];
        const double rn = pairs.normal[i].dot(r);
        const double a = pairs.normal[i].squaredNorm() > 0 ? alpha : 0.0;  // landmarks: point to point
        part[i] = pairs.weight[i] * (a * rn * rn + (1.0 - a) * r.squaredNorm());
      }
    });
    double sum = 0.0;
    for (double x : part) sum += x;
    for (std::uint32_t j = 0; j < g.size(); ++j)
      for (std::uint32_t l : neighbours[j])
        sum += lambda * (R[j] * (g[l] - g[j]) + g[j] + t[j] - g[l] - t[l]).squaredNorm();
    return sum;
  }

  /// The Gauss-Newton system at the current state for fixed pairs: the
  /// gradient side `rhs` (-J^T r) and, with `matrix`, the normal matrix J^T J
  /// into H's lower triangle (its diagonal kept in `diag`).
  void assemble(const Correspondences& pairs, double lambda, bool matrix) {
    using Mat7 = Eigen::Matrix<double, P, P>;
    using Mat37 = Eigen::Matrix<double, 3, P>;
    using Mat73 = Eigen::Matrix<double, P, 3>;
    const std::size_t m = g.size();
    const auto kk = static_cast<std::size_t>(k);
    double* val = H.valuePtr();
    if (matrix) std::fill(val, val + H.nonZeros(), 0.0);
    rhs.setZero(static_cast<Eigen::Index>(P * m));
    auto add_block = [&](std::size_t block, const Mat7& A) {
      const std::uint32_t* sl = &block_slot[block * P];
      for (int b = 0; b < P; ++b) {
        double* col = val + sl[b];
        for (int a = 0; a < P; ++a) col[a] += A(a, b);
      }
    };
    // d(R_j u + ...) for R_j <- exp(s) exp([w]x) R_j, t_j <- t_j + dt: -[R_j u]x w + R_j u s + dt.
    auto jacobian = [](const Vec3& u) {
      Mat37 J;
      J.block<3, 3>(0, 0) = -skew(u);
      J.col(3) = u;
      J.block<3, 3>(0, 4).setIdentity();
      return J;
    };
    const double alpha = o.point_to_plane;
    const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
    Mat37 J[8];  // at most 8 nodes per vertex
    Mat73 A[8];
    std::uint32_t node[8];
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const std::uint32_t v = pairs.source[i];
      if (!moves(v) || !(pairs.weight[i] > 0)) continue;
      const Vec3& nrm = pairs.normal[i];
      const double al = nrm.squaredNorm() > 0 ? alpha : 0.0;  // landmarks (no normal): point to point
      const Eigen::Matrix3d Wp = pairs.weight[i] * (al * nrm * nrm.transpose() + (1.0 - al) * I3);
      const Vec3 r = deformed(v) - pairs.target[i];
      const Vec3 Wr = Wp * r;
      const Vec3& p = key.positions[v];
      for (std::size_t a = 0; a < kk; ++a) {
        const double w = weight_of[v * kk + a];
        node[a] = node_of[v * kk + a];
        if (w == 0) {
          J[a].setZero();
          continue;
        }
        J[a] = w * jacobian(R[node[a]] * (p - g[node[a]]));
        rhs.segment<P>(P * node[a]) -= J[a].transpose() * Wr;
        if (matrix) A[a] = J[a].transpose() * Wp;
      }
      if (!matrix) continue;
      for (std::size_t a = 0; a < kk; ++a) {
        if (weight_of[v * kk + a] == 0) continue;
        for (std::size_t b = 0; b < kk; ++b) {
          if (weight_of[v * kk + b] == 0 || node[a] < node[b]) continue;
          add_block(data_block[(v * kk + a) * kk + b], A[a] * J[b]);
        }
      }
    }
    // Rigidity: for each node pair (j, l), R_j (g_l - g_j) + g_j + t_j should be g_l + t_l.
    for (std::uint32_t j = 0; j < m; ++j) {
      for (std::uint32_t e = edge_first[j]; e < edge_first[j + 1]; ++e) {
        const std::uint32_t l = neighbours[j][e - edge_first[j]];
        const Vec3 u = R[j] * (g[l] - g[j]);
        const Vec3 r = u + g[j] + t[j] - g[l] - t[l];
        const Mat37 Jj = jacobian(u);  // and -I on t_l
        rhs.segment<P>(P * j) -= lambda * Jj.transpose() * r;
        rhs.segment<3>(P * l + 4) += lambda * r;
        if (!matrix) continue;
        add_block(j, lambda * Jj.transpose() * Jj);
        Mat7 Ll = Mat7::Zero();
        Ll.block<3, 3>(4, 4) = lambda * I3;
        add_block(l, Ll);
        Mat7 C = Mat7::Zero();  // block (j, l): lambda Jj^T (-I) in l's translation columns
        C.block<P, 3>(0, 4) = -lambda * Jj.transpose();
        if (j > l)
          add_block(edge_block[e], C);
        else
          add_block(edge_block[e], C.transpose());
      }
    }
    if (matrix) {
      diag.resize(P * m);
      for (std::uint32_t j = 0; j < m; ++j)
        for (std::uint32_t a = 0; a < P; ++a) diag[P * j + a] = val[block_slot[j * P + a] + a];
    }
  }

  /// Factorises H with its diagonal raised by `damping` (Levenberg-Marquardt).
  void factorize(double damping, double lambda) {
    double* val = H.valuePtr();
    for (std::uint32_t j = 0; j < g.size(); ++j)
      for (std::uint32_t a = 0; a < P; ++a)
        val[block_slot[j * P + a] + a] = diag[P * j + a] * (1.0 + damping) + 1e-9 * (1.0 + lambda);
    node_solver.factorize(H);
    if (node_solver.info() != Eigen::Success)
      throw MeshError("deform: the graph system could not be factorised");
  }

  /// One damped Gauss-Newton (Levenberg-Marquardt) step on the node
  /// rotations, scales and translations for fixed pairs; returns how far the
  /// nodes moved (RMS, rotations counted over one node spacing). With `fresh`
  /// false the last factorisation is reused (the pairs and rotations change
  /// little from round to round), and rebuilt only if its step does not
  /// lower the energy.
  double gauss_newton_step(const Correspondences& pairs, double lambda, double& damping, bool fresh) {
    using Vec7 = Eigen::Matrix<double, P, 1>;
    const std::size_t m = g.size();
    const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
    assemble(pairs, lambda, fresh);
    if (fresh) factorize(damping, lambda);
    const double before = energy(pairs, lambda);
    const std::vector<Eigen::Matrix3d> R0 = R;
    const std::vector<double> s0 = scale;
    const std::vector<Vec3> t0 = t;
    for (int attempt = 0; attempt < 6; ++attempt) {
      const Eigen::VectorXd delta = node_solver.solve(rhs);
      if (!delta.allFinite()) throw MeshError("deform: the graph solve diverged");
      double moved2 = 0.0;
      for (std::uint32_t j = 0; j < m; ++j) {
        const Vec7 dj = delta.segment<P>(P * j);
        const Vec3 w = dj.head<3>();
        const double angle = w.norm();
        const Eigen::Matrix3d rot = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : I3;
        const double s1 = std::clamp(s0[j] * std::exp(dj[3]), 0.5 * base_scale, 2.0 * base_scale);
        const Eigen::Quaterniond q(rot * (R0[j] / s0[j]));
        R[j] = s1 * q.normalized().toRotationMatrix();
        scale[j] = s1;
        t[j] = t0[j] + dj.tail<3>();
        moved2 += dj.tail<3>().squaredNorm() + spacing * spacing * (w.squaredNorm() + dj[3] * dj[3]);
      }
      const double after = energy(pairs, lambda);
      if (after <= before) {
        last_gain = before > 0 ? (before - after) / before : 0.0;
        damping = std::max(damping / 3.0, 1e-6);
        return std::sqrt(moved2 / static_cast<double>(std::max<std::size_t>(1, m)));
      }
      R = R0;
      scale = s0;
      t = t0;
      if (fresh) {
        damping *= 10.0;
      } else {
        assemble(pairs, lambda, true);
        fresh = true;
      }
      factorize(damping, lambda);
    }
    last_gain = 0.0;
    return 0.0;  // no step lowers the energy: converged as far as these pairs go
  }

  /// Where each paired vertex should go: its partner, slid along the target's
  /// tangent plane by the point-to-plane share (the plane term as a moving target).
  Vec3 goal(const Vec3& x, const Vec3& q, const Vec3& n) const {
    const Vec3 d = q - x;
    return x + o.point_to_plane * n * n.dot(d) + (1.0 - o.point_to_plane) * d;
  }
};

KeyFrameDeformer::KeyFrameDeformer(const Mesh& key, const DeformOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
  impl_->key.positions = key.positions;
  impl_->key.faces = key.faces;
  impl_->build();
}

KeyFrameDeformer::~KeyFrameDeformer() = default;

std::size_t KeyFrameDeformer::node_count() const { return impl_->g.size(); }
double KeyFrameDeformer::node_spacing() const { return impl_->spacing; }
std::vector<Vec3> KeyFrameDeformer::graph_positions() const { return impl_->positions(); }

void KeyFrameDeformer::set_transform(const Similarity& s) {
  Impl& d = *impl_;
  d.warm = false;  // a new start: the full stiffness schedule again
  d.prev_t.clear();
  d.base_scale = s.scale;
  for (std::size_t j = 0; j < d.g.size(); ++j) {
    d.R[j] = s.scale * s.rotation;
    d.scale[j] = s.scale;
    d.t[j] = s.apply(d.g[j]) - d.g[j];
  }
}

void KeyFrameDeformer::set_landmarks(const std::vector<std::uint32_t>& key_vertices,
                                     const std::vector<Vec3>& targets) {
  Impl& d = *impl_;
  if (key_vertices.size() != targets.size())
    throw MeshError("deform: landmark vertices and targets differ in number");
  for (std::uint32_t v : key_vertices)
    if (v >= d.key.positions.size()) throw MeshError("deform: a landmark vertex is out of range");
  d.landmark_vertex = key_vertices;
  d.landmark_target = targets;
}

std::vector<Vec3> KeyFrameDeformer::deform(const Mesh& target, const TriangleBvh& target_bvh,
                                           DeformReport* report) {
  const auto start = std::chrono::steady_clock::now();
  Impl& d = *impl_;
  if (target.faces.empty()) throw MeshError("deform: the target frame is empty");
  const std::vector<Vec3> target_normals = face_normals(target);
  const CorrespondOptions co = d.pair_options();
  const std::size_t n = d.key.positions.size(), m = d.g.size();
  DeformReport rep;
  std::vector<Vec3> x(n), nx(n);
  Correspondences pairs;
  auto pair_up = [&](const std::vector<Vec3>& at, const std::vector<Vec3>& normals) {
    pairs = correspond(at, normals, target, target_bvh, target_normals, co);
    rep.pairs = pairs.size();
    rep.rejected = pairs.rejected_distance + pairs.rejected_normal + pairs.rejected_claim;
  };
  // Reverse pairs: target vertices to their nearest deformed key vertex. They
  // hold the key where closest points alone let it slide along the surface
  // (a limb moving along its own axis), since the target's ends must be covered.
  const std::vector<Vec3> target_vertex_normals =
      d.o.reverse_pairs ? vertex_normals(target) : std::vector<Vec3>{};
  std::vector<std::uint32_t> reverse_from;
  {
    const std::size_t want = std::max<std::size_t>(1, n / 2);
    const std::size_t step = std::max<std::size_t>(1, target.positions.size() / want);
    for (std::size_t i = 0; i < target.positions.size(); i += step)
      reverse_from.push_back(static_cast<std::uint32_t>(i));
  }
  auto add_reverse_pairs = [&] {
    const PointTree tree(x);
    const double cos_max = std::cos(co.max_normal_angle * M_PI / 180.0);
    std::vector<std::uint32_t> nearest(reverse_from.size());
    std::vector<double> dist(reverse_from.size());
    parallel_for(reverse_from.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const PointTree::Nearest near = tree.nearest(target.positions[reverse_from[i]]);
        nearest[i] = static_cast<std::uint32_t>(near.index);
        dist[i] = std::sqrt(near.squared_distance);
      }
    });
    for (std::size_t i = 0; i < reverse_from.size(); ++i) {
      const std::uint32_t tv = reverse_from[i], v = nearest[i];
      if (co.max_distance > 0 && dist[i] > co.max_distance) continue;
      if (target_vertex_normals[tv].dot(nx[v]) < cos_max) continue;
      pairs.source.push_back(v);
      pairs.target.push_back(target.positions[tv]);
      pairs.normal.push_back(target_vertex_normals[tv]);
      pairs.weight.push_back(co.sigma > 0 ? std::exp(-dist[i] * dist[i] / (2 * co.sigma * co.sigma)) : 1.0);
    }
  };
  std::size_t node_edges = 0;
  for (const auto& l : d.neighbours) node_edges += l.size();
  // Warm-started (the graph already fits the previous frame): first the whole
  // key moves rigidly onto the frame (trimmed ICP: the body's walk and turn,
  // which closest points alone recover slowly along the surface), then the
  // last, softest level only.
  if (d.warm && d.o.predict && d.prev_t.size() == m) {
    // Constant velocity: the nodes carry on as they moved from the frame before.
    for (std::size_t j = 0; j < m; ++j) {
      const Vec3 step_t = d.t[j] - d.prev_t[j];
      d.prev_t[j] = d.t[j];
      d.t[j] += step_t;
    }
  } else {
    d.prev_t = d.t;
  }
  if (d.warm && d.o.rigid_prefit > 0) {
    x = d.positions();
    const std::size_t step = std::max<std::size_t>(1, n / 3000);
    std::vector<Vec3> from;
    for (std::size_t v = 0; v < n; v += step) from.push_back(x[v]);
    const Similarity q = refine_icp(from, target_bvh, Similarity{}, d.o.rigid_prefit, false, d.spacing);
    for (std::size_t j = 0; j < m; ++j) {
      d.R[j] = q.rotation * d.R[j];
      d.t[j] = q.apply(d.g[j] + d.t[j]) - d.g[j];
    }
  }
  const std::size_t first_level = d.warm && !d.o.stiffness.empty() ? d.o.stiffness.size() - 1 : 0;
  // Landmarks (cold starts only): first they alone pull the graph, through the
  // stiff levels (the pose may be too far for closest points), then they join
  // the closest-point pairs in all levels but the last (they are approximate).
  const bool landmarks = !d.warm && !d.landmark_vertex.empty();
  const std::size_t levels = d.o.stiffness.size();
  const std::size_t landmark_levels = landmarks ? std::max<std::size_t>(1, levels - 1) : 0;
  auto add_landmarks = [&] {
    const double w = static_cast<double>(n) / static_cast<double>(d.landmark_vertex.size());
    for (std::size_t i = 0; i < d.landmark_vertex.size(); ++i) {
      pairs.source.push_back(d.landmark_vertex[i]);
      pairs.target.push_back(d.landmark_target[i]);
      pairs.normal.push_back(Vec3::Zero());  // point to point
      pairs.weight.push_back(w);
    }
  };
  d.warm = true;
  for (std::size_t step = 0; step < levels + landmark_levels; ++step) {
    // Landmark-only steps first (step < landmark_levels), then the regular levels.
    const bool only_landmarks = step < landmark_levels;
    const std::size_t level = only_landmarks ? step : step - landmark_levels;
    if (level < first_level) continue;
    // The regulariser scaled to the data term: per node edge as much as per pair.
    const double lambda = d.o.stiffness[level] * static_cast<double>(n) /
                          static_cast<double>(std::max<std::size_t>(1, node_edges));
    bool converged = false;
    double damping = 1e-4;
    // The normal matrix is rebuilt and factorised every few rounds only (and
    // whenever a step with the old one fails to lower the energy).
    constexpr int kRefactorEvery = 8;
    for (int it = 0; it < d.o.iterations; ++it) {
      ++rep.iterations;
      x = d.positions();
      parallel_for(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) nx[v] = d.deformed_normal(static_cast<std::uint32_t>(v));
      });
      if (only_landmarks) {
        pairs = Correspondences{};
      } else {
        pair_up(x, nx);
        if (d.o.reverse_pairs) add_reverse_pairs();
      }
      if (landmarks && level + 1 < levels) add_landmarks();
      const double moved = d.gauss_newton_step(pairs, lambda, damping, it % kRefactorEvery == 0);
      if (moved < d.o.tolerance * d.spacing || d.last_gain < d.o.energy_tolerance) {
        converged = true;
        break;
      }
    }
    rep.converged = converged;
  }
  d.landmark_vertex.clear();  // used once
  x = d.positions();
  const std::vector<Vec3> graph = x;
  // Fine fit: per-vertex positions pulled to their pairs, held to the graph's shape by a membrane.
  if (d.o.fine_iterations > 0) {
    parallel_for(n, [&](std::size_t b, std::size_t e) {
      for (std::size_t v = b; v < e; ++v) nx[v] = d.deformed_normal(static_cast<std::uint32_t>(v));
    });
    Eigen::MatrixXd y(static_cast<Eigen::Index>(n), 3), b(static_cast<Eigen::Index>(n), 3);
    for (std::size_t v = 0; v < n; ++v) y.row(static_cast<Eigen::Index>(v)) = graph[v].transpose();
    const double mu = d.o.fine_stiffness;
    const Eigen::MatrixXd Ly = d.laplacian * y;
    for (int r = 0; r < d.o.fine_iterations; ++r) {
      pair_up(x, nx);
      SparseMatrix A = mu * d.laplacian;
      b = mu * Ly;
      std::vector<double> wdiag(n, 0.0);
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        const std::uint32_t v = pairs.source[i];
        wdiag[v] = pairs.weight[i];
        b.row(v) += pairs.weight[i] * d.goal(x[v], pairs.target[i], pairs.normal[i]).transpose();
      }
      for (std::size_t v = 0; v < n; ++v) {
        const double w = wdiag[v] + 1e-6 * mu;  // unpaired vertices follow the membrane
        A.valuePtr()[d.fine_diag_slot[v]] += w;
        if (wdiag[v] == 0) b.row(static_cast<Eigen::Index>(v)) += 1e-6 * mu * x[v].transpose();
      }
      if (!d.fine_analyzed) {
        d.fine_solver.analyzePattern(A);
        d.fine_analyzed = true;
      }
      d.fine_solver.factorize(A);
      if (d.fine_solver.info() != Eigen::Success)
        throw MeshError("deform: the fine fit could not be factorised");
      const Eigen::MatrixXd xs = d.fine_solver.solve(b);
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3 p = xs.row(static_cast<Eigen::Index>(v)).transpose();
        if (!p.allFinite()) throw MeshError("deform: the fine fit diverged");
        x[v] = p;
      }
    }
  }
  // Faces the fine fit turned over against the graph: their corners and the
  // ring around them are filled in again from the fitted vertices around them,
  // keeping the graph's shape (membrane with the rest held); should folds
  // remain, the region goes back to the graph's positions (a wider one each
  // round), and at last the graph's positions are returned.
  auto count_folds = [&](std::vector<std::uint8_t>* mark) {
    std::size_t folds = 0;
    for (const Tri& f : d.key.faces) {
      const Vec3 a = (graph[f[1]] - graph[f[0]]).cross(graph[f[2]] - graph[f[0]]);
      const Vec3 b = (x[f[1]] - x[f[0]]).cross(x[f[2]] - x[f[0]]);
      if (a.dot(b) >= 0) continue;
      ++folds;
      if (mark)
        for (std::uint32_t v : f) (*mark)[v] = 1;
    }
    return folds;
  };
  auto widen = [&](std::vector<std::uint8_t>& mark) {
    std::vector<std::uint8_t> wider = mark;
    for (const Tri& f : d.key.faces) {
      if (mark[f[0]] || mark[f[1]] || mark[f[2]])
        for (std::uint32_t v : f) wider[v] = 1;
    }
    mark.swap(wider);
  };
  std::vector<std::uint8_t> mark(n, 0);
  if (d.o.fine_iterations > 0 && count_folds(&mark) > 0) {
    widen(mark);
    // Marked vertices: L x = L graph; the others held where the fit put them.
    constexpr double kHold = 1e6;
    SparseMatrix A = d.laplacian;
    Eigen::MatrixXd y(static_cast<Eigen::Index>(n), 3);
    for (std::size_t v = 0; v < n; ++v) y.row(static_cast<Eigen::Index>(v)) = graph[v].transpose();
    Eigen::MatrixXd b = d.laplacian * y;
    for (std::size_t v = 0; v < n; ++v) {
      const double w = mark[v] ? 1e-9 : kHold;
      A.valuePtr()[d.fine_diag_slot[v]] += w;
      b.row(static_cast<Eigen::Index>(v)) += w * (mark[v] ? graph[v] : x[v]).transpose();
    }
    d.fine_solver.factorize(A);
    if (d.fine_solver.info() == Eigen::Success) {
      const Eigen::MatrixXd xs = d.fine_solver.solve(b);
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3 p = xs.row(static_cast<Eigen::Index>(v)).transpose();
        if (mark[v] && p.allFinite()) x[v] = p;
      }
    }
    std::fill(mark.begin(), mark.end(), 0);
  }
  for (int round = 0; round < 4 && count_folds(&mark) > 0; ++round) {
    for (int grow = 0; grow <= round; ++grow) widen(mark);
    for (std::size_t v = 0; v < n; ++v) {
      if (mark[v]) x[v] = graph[v];
    }
  }
  rep.folded_faces = count_folds(nullptr);
  if (rep.folded_faces > 0) {
    x = graph;
    rep.folded_faces = 0;
  }
  // Report: the fit of the final positions to their pairs.
  pair_up(x, nx);
  double sq = 0.0;
  for (std::size_t i = 0; i < pairs.size(); ++i) sq += (x[pairs.source[i]] - pairs.target[i]).squaredNorm();
  rep.fit_rms = pairs.size() ? std::sqrt(sq / static_cast<double>(pairs.size())) : 0.0;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report) *report = rep;
  return x;
}

}  // namespace tempomesh
