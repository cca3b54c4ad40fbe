#include "tempomesh/correspond/landmarks.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/topology.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>

namespace tempomesh {
namespace {

std::vector<double> dijkstra(const VertexAdjacency& g, std::uint32_t source) {
  std::vector<double> d(g.first.size() - 1, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  d[source] = 0.0;
  queue.push({0.0, source});
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (dv > d[v]) continue;
    for (std::uint32_t e = g.first[v]; e < g.first[v + 1]; ++e) {
      const double nd = dv + g.length[e];
      if (nd < d[g.next[e]]) {
        d[g.next[e]] = nd;
        queue.push({nd, g.next[e]});
      }
    }
  }
  return d;
}

}  // namespace

std::vector<double> edge_graph_distances(const Mesh& mesh, std::uint32_t source) {
  if (source >= mesh.positions.size())
    throw MeshError("geodesic distances: the source vertex is out of range");
  return dijkstra(vertex_adjacency(mesh), source);
}

GeodesicLandmarks geodesic_extremities(const Mesh& mesh, std::size_t count) {
  const VertexAdjacency g = vertex_adjacency(mesh);
  const std::size_t n = mesh.positions.size();
  if (g.next.empty()) throw MeshError("geodesic extremities: the mesh has no edges");
  // The largest component (union-find over the edges).
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::uint32_t v = 0; v < n; ++v)
    for (std::uint32_t e = g.first[v]; e < g.first[v + 1]; ++e) parent[find(v)] = find(g.next[e]);
  std::vector<std::uint32_t> size(n, 0);
  for (std::uint32_t v = 0; v < n; ++v) ++size[find(v)];
  const auto root = static_cast<std::uint32_t>(std::max_element(size.begin(), size.end()) - size.begin());
  std::uint32_t seed = 0;
  while (find(seed) != root) ++seed;
  auto farthest = [&](const std::vector<double>& d) {
    std::uint32_t best = seed;
    for (std::uint32_t v = 0; v < n; ++v)
      if (std::isfinite(d[v]) && d[v] > d[best]) best = v;
    return best;
  };
  GeodesicLandmarks out;
  std::vector<std::vector<double>> dist;
  std::vector<double> nearest = dijkstra(g, seed);
  const std::uint32_t first = farthest(nearest);
  std::fill(nearest.begin(), nearest.end(), std::numeric_limits<double>::infinity());
  for (std::uint32_t next = first; out.vertex.size() < count;) {
    out.vertex.push_back(next);
    dist.push_back(dijkstra(g, next));
    for (std::uint32_t v = 0; v < n; ++v) nearest[v] = std::min(nearest[v], dist.back()[v]);
    next = farthest(nearest);
    if (!(nearest[next] > 0)) break;  // every vertex chosen
  }
  const auto k = static_cast<Eigen::Index>(out.vertex.size());
  out.distance.resize(k, k);
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = 0; j < k; ++j)
      out.distance(i, j) = dist[static_cast<std::size_t>(i)][out.vertex[static_cast<std::size_t>(j)]];
  return out;
}

std::vector<LandmarkMatch> match_landmarks(const GeodesicLandmarks& a, const GeodesicLandmarks& b,
                                           std::size_t keep) {
  const std::size_t na = a.vertex.size(), nb = b.vertex.size();
  if (na < 3 || nb < na)
    throw MeshError(
        "landmark matching: needs at least 3 landmarks and no more in the first set than in the second");
  if (na > 8 || nb > 10) throw MeshError("landmark matching: at most 8 and 10 landmarks");
  const std::size_t pair_count = na * (na - 1) / 2;  // exact: one of two consecutive numbers is even
  const double pairs = static_cast<double>(pair_count);
  std::vector<LandmarkMatch> best;  // sorted by cost, at most `keep`
  std::vector<std::uint32_t> assign(na);
  std::vector<char> used(nb, 0);
  auto bound = [&] {
    return best.size() < keep ? std::numeric_limits<double>::infinity() : best.back().cost;
  };
  // Depth-first over assignments; the partial cost only grows, so branches beyond the bound are cut.
  std::function<void(std::size_t, double)> search = [&](std::size_t i, double cost) {
    if (cost / pairs >= bound()) return;
    if (i == na) {
      LandmarkMatch m;
      for (std::size_t s = 0; s < na; ++s) {
        m.source.push_back(a.vertex[s]);
        m.target.push_back(b.vertex[assign[s]]);
      }
      m.cost = cost / pairs;
      best.insert(std::upper_bound(best.begin(), best.end(), m.cost,
                                   [](double c, const LandmarkMatch& x) { return c < x.cost; }),
                  m);
      if (best.size() > keep) best.pop_back();
      return;
    }
    for (std::uint32_t c = 0; c < nb; ++c) {
      if (used[c]) continue;
      double add = 0.0;
      for (std::size_t s = 0; s < i; ++s) {
        const double da = a.distance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(s));
        const double db = b.distance(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(assign[s]));
        add += da + db > 0 ? std::abs(da - db) / (da + db) : 0.0;
      }
      used[c] = 1;
      assign[i] = c;
      search(i + 1, cost + add);
      used[c] = 0;
    }
  };
  search(0, 0.0);
  return best;
}

}  // namespace tempomesh
