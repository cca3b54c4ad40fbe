#include "tempomesh/deform/detail/deformer.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace tempomesh {

std::uint32_t value_slot(const SparseMatrix& A, std::uint32_t r, std::uint32_t c) {
  const auto* inner = A.innerIndexPtr();
  const auto* it =
      std::lower_bound(inner + A.outerIndexPtr()[c], inner + A.outerIndexPtr()[c + 1], static_cast<int>(r));
  return static_cast<std::uint32_t>(it - inner);
}

namespace {

/// Dijkstra over a mesh's edges from one vertex up to a radius; its buffers reused from ball to
/// ball (each ball resets what it touched).
class GeodesicBall {
 public:
  explicit GeodesicBall(const VertexAdjacency& adj)
      : adj_(adj), best_(adj.first.size() - 1, std::numeric_limits<double>::infinity()) {}
  /// visit(v, d) for every vertex within `radius` of `src` (once, at its distance).
  template <class Visit>
  void grow(std::uint32_t src, double radius, Visit&& visit) {
    std::vector<std::pair<std::uint32_t, double>> seen;
    queue_.push({0.0, src});
    best_[src] = 0.0;
    seen.emplace_back(src, 0.0);
    while (!queue_.empty()) {
      const auto [d, v] = queue_.top();
      queue_.pop();
      if (d > best_[v]) continue;
      visit(v, d);
      for (std::uint32_t e = adj_.first[v]; e < adj_.first[v + 1]; ++e) {
        const std::uint32_t w = adj_.next[e];
        const double nd = d + adj_.length[e];
        if (nd <= radius && nd < best_[w]) {
          if (!std::isfinite(best_[w])) seen.emplace_back(w, nd);
          best_[w] = nd;
          queue_.push({nd, w});
        }
      }
    }
    for (const auto& s : seen) best_[s.first] = std::numeric_limits<double>::infinity();
  }

 private:
  using Item = std::pair<double, std::uint32_t>;
  const VertexAdjacency& adj_;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue_;
  std::vector<double> best_;
};

}  // namespace

void KeyFrameDeformer::Impl::build() {
  const std::size_t n = key.positions.size();
  if (n == 0 || key.faces.empty()) throw MeshError("deform: the key frame is empty");
  k = std::clamp(o.nodes_per_vertex, 1, 8);
  const EdgeStats es = edge_stats(key);
  spacing = o.node_spacing > 0 ? o.node_spacing : 4.0 * es.mean;
  if (!(spacing > 0)) throw MeshError("deform: the key frame has no extent");
  key_normals = vertex_normals(key);
  const VertexAdjacency adj = vertex_adjacency(key);
  // Nodes: greedy geodesic sampling, a vertex becomes a node when no node is within `spacing`.
  GeodesicBall ball(adj);
  std::vector<double> near(n, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> node_vertex;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (near[v] <= spacing || adj.first[v] == adj.first[v + 1]) continue;  // covered, or isolated
    node_vertex.push_back(v);
    ball.grow(v, spacing, [&](std::uint32_t w, double d) { near[w] = std::min(near[w], d); });
  }
  const std::size_t m = node_vertex.size();
  g.resize(m);
  for (std::size_t j = 0; j < m; ++j) g[j] = key.positions[node_vertex[j]];
  // Weights: the k geodesically nearest nodes within 2 spacings (Sumner et al.: (1 - d / d_max)^2,
  // d_max the distance to the (k+1)-th).
  const std::size_t slots = static_cast<std::size_t>(k) + 1;
  std::vector<std::pair<double, std::uint32_t>> cand(n * slots, {std::numeric_limits<double>::infinity(), 0});
  for (std::uint32_t j = 0; j < m; ++j) {
    ball.grow(node_vertex[j], 2.0 * spacing, [&](std::uint32_t w, double d) {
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
  weigh(cand);
  R.assign(m, Eigen::Matrix3d::Identity());
  t.assign(m, Vec3::Zero());
  scale.assign(m, 1.0);
  lay_out_system();
  lay_out_fine_fit(adj);
}

void KeyFrameDeformer::Impl::weigh(const std::vector<std::pair<double, std::uint32_t>>& cand) {
  const std::size_t n = key.positions.size(), m = g.size(), slots = static_cast<std::size_t>(k) + 1;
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
  std::vector<std::uint32_t> fill(vertex_first.begin(), vertex_first.end() - 1);
  for (std::size_t s2 = 0; s2 < node_of.size(); ++s2) {
    if (weight_of[s2] <= 0) continue;
    const std::uint32_t at = fill[node_of[s2]]++;
    vertex_list[at] = static_cast<std::uint32_t>(s2 / static_cast<std::size_t>(k));
    vertex_weight[at] = weight_of[s2];
  }
}

void KeyFrameDeformer::Impl::lay_out_system() {
  const std::size_t n = key.positions.size(), m = g.size();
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
        trip.emplace_back(P * r + static_cast<std::uint32_t>(a), P * c + static_cast<std::uint32_t>(b), 0.0);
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
}

void KeyFrameDeformer::Impl::lay_out_fine_fit(const VertexAdjacency& adj) {
  // Fine fit: uniform Laplacian over the key's edges.
  const std::size_t n = key.positions.size();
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

std::vector<Vec3> KeyFrameDeformer::Impl::positions() const {
  std::vector<Vec3> x(key.positions.size());
  parallel_for(x.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t v = b; v < e; ++v)
      x[v] =
          moves(static_cast<std::uint32_t>(v)) ? deformed(static_cast<std::uint32_t>(v)) : key.positions[v];
  });
  return x;
}

CorrespondOptions KeyFrameDeformer::Impl::pair_options() const {
  CorrespondOptions c = o.correspond;
  if (!(c.max_distance > 0)) c.max_distance = 3.0 * spacing;
  if (!(c.sigma > 0)) c.sigma = spacing;
  return c;
}

}  // namespace tempomesh
