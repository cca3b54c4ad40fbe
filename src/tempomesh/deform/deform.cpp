#include "tempomesh/deform/deform.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/eval/detail/point_kdtree.h"

#include <Eigen/SVD>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

namespace tempomesh {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

using Cloud = detail::PointCloudAdaptor;
using KdTree = detail::PointKdTree;

/// Vertex adjacency with edge lengths, compressed rows.
struct Graph {
  std::vector<std::uint32_t> first, next;
  std::vector<double> length;
};

Graph vertex_graph(const Mesh& m) {
  Graph g;
  const std::vector<Edge> edges = unique_edges(m);
  g.first.assign(m.positions.size() + 1, 0);
  for (const Edge& e : edges) {
    ++g.first[e.v0 + 1];
    ++g.first[e.v1 + 1];
  }
  for (std::size_t v = 0; v < m.positions.size(); ++v) g.first[v + 1] += g.first[v];
  g.next.resize(g.first.back());
  g.length.resize(g.first.back());
  std::vector<std::uint32_t> fill(g.first.begin(), g.first.end() - 1);
  for (const Edge& e : edges) {
    const double l = (m.positions[e.v0] - m.positions[e.v1]).norm();
    g.next[fill[e.v0]] = e.v1;
    g.length[fill[e.v0]++] = l;
    g.next[fill[e.v1]] = e.v0;
    g.length[fill[e.v1]++] = l;
  }
  return g;
}

/// The scaled rotation s R best taking the `before` offsets to the `after` ones, given
/// cov = sum w after before^T and var = sum w |before|^2 (Umeyama, no reflection).
/// The scale is kept within [0.5, 2].
Eigen::Matrix3d nearest_similarity(const Eigen::Matrix3d& cov, double var) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  const Vec3 sv = svd.singularValues();
  const double trace = sv[0] + sv[1] + d(2, 2) * sv[2];
  const double scale = var > 0 ? std::clamp(trace / var, 0.5, 2.0) : 1.0;
  return scale * (svd.matrixU() * d * svd.matrixV().transpose());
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
  // Global step: node x node matrix with a fixed pattern.
  SparseMatrix M;
  Eigen::SimplicialLDLT<SparseMatrix> node_solver;
  std::vector<std::uint32_t> data_slot;   // per vertex, k x k: index into M's values of (node a, node b)
  std::vector<std::uint32_t> edge_slot;   // per node edge (j, l) in neighbours order: M(j, l)
  std::vector<std::uint32_t> diag_slot;   // per node: M(j, j)
  std::vector<std::uint32_t> fine_diag_slot;  // per vertex: the Laplacian's (v, v)
  bool warm = false;                      // a deform call has run since the graph was set
  std::vector<Vec3> prev_t;               // node translations one frame earlier (for the prediction)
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
    const Graph adj = vertex_graph(key);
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
    std::vector<std::pair<double, std::uint32_t>> cand(n * slots, {std::numeric_limits<double>::infinity(), 0});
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
      for (int i = 0; i < k; ++i) weight_of[v * static_cast<std::size_t>(k) + static_cast<std::size_t>(i)] /= sum;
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
    // The node system's pattern: diagonal plus graph edges (co-influence covers the data term).
    std::vector<Eigen::Triplet<double>> trip;
    for (std::uint32_t j = 0; j < m; ++j) {
      trip.emplace_back(j, j, 1.0);
      for (std::uint32_t l : neighbours[j]) trip.emplace_back(j, l, 0.0);
    }
    M.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
    M.setFromTriplets(trip.begin(), trip.end());
    M.makeCompressed();
    node_solver.analyzePattern(M);
    auto slot_of = [&](const SparseMatrix& A, std::uint32_t r, std::uint32_t c) {
      // Column-major: column c's rows are sorted.
      const auto* inner = A.innerIndexPtr();
      const auto b = A.outerIndexPtr()[c], e = A.outerIndexPtr()[c + 1];
      const auto* it = std::lower_bound(inner + b, inner + e, static_cast<int>(r));
      return static_cast<std::uint32_t>(it - inner);
    };
    diag_slot.resize(m);
    for (std::uint32_t j = 0; j < m; ++j) {
      diag_slot[j] = slot_of(M, j, j);
      for (std::uint32_t l : neighbours[j]) edge_slot.push_back(slot_of(M, j, l));
    }
    data_slot.assign(n * static_cast<std::size_t>(k) * static_cast<std::size_t>(k), 0);
    for (std::uint32_t v = 0; v < n; ++v)
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) {
          const std::size_t sa = v * static_cast<std::size_t>(k) + static_cast<std::size_t>(a);
          const std::size_t sb = v * static_cast<std::size_t>(k) + static_cast<std::size_t>(b);
          if (weight_of[sa] > 0 && weight_of[sb] > 0)
            data_slot[sa * static_cast<std::size_t>(k) + static_cast<std::size_t>(b)] = slot_of(M, node_of[sa], node_of[sb]);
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
    for (std::uint32_t v = 0; v < n; ++v) fine_diag_slot[v] = slot_of(laplacian, v, v);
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
      for (std::size_t v = b; v < e; ++v) x[v] = moves(static_cast<std::uint32_t>(v)) ? deformed(static_cast<std::uint32_t>(v)) : key.positions[v];
    });
    return x;
  }

  CorrespondOptions pair_options() const {
    CorrespondOptions c = o.correspond;
    if (!(c.max_distance > 0)) c.max_distance = 3.0 * spacing;
    if (!(c.sigma > 0)) c.sigma = spacing;
    return c;
  }

  /// Where each paired vertex should go: its partner, slid along the target's
  /// tangent plane by the point-to-plane share (the plane term as a moving target).
  Vec3 goal(const Vec3& x, const Vec3& q, const Vec3& n) const {
    const Vec3 d = q - x;
    return x + o.point_to_plane * n * n.dot(d) + (1.0 - o.point_to_plane) * d;
  }
};

KeyFrameDeformer::KeyFrameDeformer(const Mesh& key, const DeformOptions& options) : impl_(std::make_unique<Impl>()) {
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
  for (std::size_t j = 0; j < d.g.size(); ++j) {
    d.R[j] = s.scale * s.rotation;  // a scaled rotation: the local steps turn it into a rotation again
    d.t[j] = s.apply(d.g[j]) - d.g[j];
  }
}

std::vector<Vec3> KeyFrameDeformer::deform(const Mesh& target, const TriangleBvh& target_bvh, DeformReport* report) {
  const auto start = std::chrono::steady_clock::now();
  Impl& d = *impl_;
  if (target.faces.empty()) throw MeshError("deform: the target frame is empty");
  const std::vector<Vec3> target_normals = face_normals(target);
  const CorrespondOptions co = d.pair_options();
  const std::size_t n = d.key.positions.size(), m = d.g.size();
  const auto kk = static_cast<std::size_t>(d.k);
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
  const std::vector<Vec3> target_vertex_normals = d.o.reverse_pairs ? vertex_normals(target) : std::vector<Vec3>{};
  std::vector<std::uint32_t> reverse_from;
  {
    const std::size_t want = std::max<std::size_t>(1, n / 2);
    const std::size_t step = std::max<std::size_t>(1, target.positions.size() / want);
    for (std::size_t i = 0; i < target.positions.size(); i += step) reverse_from.push_back(static_cast<std::uint32_t>(i));
  }
  auto add_reverse_pairs = [&] {
    Cloud cloud{x};
    KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    const double cos_max = std::cos(co.max_normal_angle * M_PI / 180.0);
    std::vector<std::uint32_t> nearest(reverse_from.size());
    std::vector<double> dist(reverse_from.size());
    parallel_for(reverse_from.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        std::size_t idx = 0;
        double d2 = 0.0;
        tree.knnSearch(target.positions[reverse_from[i]].data(), 1, &idx, &d2);
        nearest[i] = static_cast<std::uint32_t>(idx);
        dist[i] = std::sqrt(d2);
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
  Eigen::MatrixXd rhs(static_cast<Eigen::Index>(m), 3), sol;
  std::vector<Vec3> goal_of(n);
  std::vector<double> goal_w(n);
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
  d.warm = true;
  for (std::size_t level = first_level; level < d.o.stiffness.size(); ++level) {
    // The regulariser scaled to the data term: per node edge as much as per pair.
    const double lambda = d.o.stiffness[level] * static_cast<double>(n) / static_cast<double>(std::max<std::size_t>(1, node_edges));
    bool converged = false;
    for (int it = 0; it < d.o.iterations; ++it) {
      ++rep.iterations;
      x = d.positions();
      parallel_for(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) nx[v] = d.deformed_normal(static_cast<std::uint32_t>(v));
      });
      pair_up(x, nx);
      if (d.o.reverse_pairs) add_reverse_pairs();
      // Global step: node translations with the rotations fixed.
      double* val = d.M.valuePtr();
      std::fill(val, val + d.M.nonZeros(), 0.0);
      rhs.setZero();
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        const std::uint32_t v = pairs.source[i];
        if (!d.moves(v)) continue;
        const double W = pairs.weight[i];
        // x_v = c_v + sum_j w_j t_j; wanted: goal.
        Vec3 c = x[v];
        for (std::size_t a = 0; a < kk; ++a) c -= d.weight_of[v * kk + a] * d.t[d.node_of[v * kk + a]];
        const Vec3 b = d.goal(x[v], pairs.target[i], pairs.normal[i]) - c;
        for (std::size_t a = 0; a < kk; ++a) {
          const double wa = d.weight_of[v * kk + a];
          if (wa == 0) continue;
          rhs.row(d.node_of[v * kk + a]) += W * wa * b.transpose();
          for (std::size_t bb = 0; bb < kk; ++bb) {
            const double wb = d.weight_of[v * kk + bb];
            if (wb != 0) val[d.data_slot[(v * kk + a) * kk + bb]] += W * wa * wb;
          }
        }
      }
      std::size_t e_at = 0;
      for (std::uint32_t j = 0; j < m; ++j) {
        for (std::uint32_t l : d.neighbours[j]) {
          // || t_j - t_l - (I - R_j)(g_l - g_j) ||^2 for each ordered pair (j, l). Both (j, l) and (l, j)
          // add -lambda to entries (j, l) and (l, j); each entry is written once, from its own row's list.
          const Vec3 dj = (d.g[l] - d.g[j]) - d.R[j] * (d.g[l] - d.g[j]);
          val[d.diag_slot[j]] += lambda;
          val[d.diag_slot[l]] += lambda;
          val[d.edge_slot[e_at++]] -= 2.0 * lambda;
          rhs.row(j) += lambda * dj.transpose();
          rhs.row(l) -= lambda * dj.transpose();
        }
        // A little damping towards the current state keeps nodes without pairs or neighbours in place.
        val[d.diag_slot[j]] += 1e-6 * (1.0 + lambda);
        rhs.row(j) += 1e-6 * (1.0 + lambda) * d.t[j].transpose();
      }
      d.node_solver.factorize(d.M);
      if (d.node_solver.info() != Eigen::Success) throw MeshError("deform: the graph system could not be factorised");
      sol = d.node_solver.solve(rhs);
      double moved2 = 0.0;
      for (std::uint32_t j = 0; j < m; ++j) {
        const Vec3 tj = sol.row(j).transpose();
        if (!tj.allFinite()) throw MeshError("deform: the graph solve diverged");
        moved2 += (tj - d.t[j]).squaredNorm();
        d.t[j] = tj;
      }
      const double moved = std::sqrt(moved2 / static_cast<double>(std::max<std::size_t>(1, m)));
      // Local step: each node's scaled rotation from how its neighbourhood moved
      // and where its vertices' pairs want them (regulariser and data weighted as in the global step).
      std::fill(goal_of.begin(), goal_of.end(), Vec3::Zero());
      std::fill(goal_w.begin(), goal_w.end(), 0.0);
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        const std::uint32_t v = pairs.source[i];
        goal_of[v] = d.goal(x[v], pairs.target[i], pairs.normal[i]);
        goal_w[v] = pairs.weight[i];
      }
      parallel_for(m, [&](std::size_t b, std::size_t e) {
        for (std::size_t j = b; j < e; ++j) {
          Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
          double var = 0.0;
          const Vec3 pj = d.g[j] + d.t[j];
          for (std::uint32_t l : d.neighbours[j]) {
            const Vec3 before = d.g[l] - d.g[j], after = (d.g[l] + d.t[l]) - pj;
            cov += lambda * after * before.transpose();
            var += lambda * before.squaredNorm();
          }
          for (std::uint32_t s2 = d.vertex_first[j]; s2 < d.vertex_first[j + 1]; ++s2) {
            const std::uint32_t v = d.vertex_list[s2];
            const double w = goal_w[v] * d.vertex_weight[s2];
            if (w == 0) continue;
            const Vec3 before = d.key.positions[v] - d.g[j], after = goal_of[v] - pj;
            cov += w * after * before.transpose();
            var += w * before.squaredNorm();
          }
          if (var > 0) d.R[j] = nearest_similarity(cov, var);
        }
      });
      if (moved < d.o.tolerance * d.spacing) {
        converged = true;
        break;
      }
    }
    rep.converged = converged;
  }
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
      if (d.fine_solver.info() != Eigen::Success) throw MeshError("deform: the fine fit could not be factorised");
      const Eigen::MatrixXd xs = d.fine_solver.solve(b);
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3 p = xs.row(static_cast<Eigen::Index>(v)).transpose();
        if (!p.allFinite()) throw MeshError("deform: the fine fit diverged");
        x[v] = p;
      }
    }
  }
  // Faces the fine fit turned over against the graph: their corners, and the
  // faces around them, go back to the graph's positions (a wider region each
  // round); should folds remain, the graph's positions are returned.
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
  std::vector<std::uint8_t> mark(n, 0);
  for (int round = 0; round < 4 && count_folds(&mark) > 0; ++round) {
    for (int grow = 0; grow <= round; ++grow) {
      std::vector<std::uint8_t> wider = mark;
      for (const Tri& f : d.key.faces) {
        if (mark[f[0]] || mark[f[1]] || mark[f[2]])
          for (std::uint32_t v : f) wider[v] = 1;
      }
      mark.swap(wider);
    }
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
