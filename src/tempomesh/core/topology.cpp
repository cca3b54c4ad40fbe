#include "tempomesh/core/topology.h"

#include "tempomesh/core/geometry.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <queue>

namespace tempomesh {
namespace {

/// Union-find with path halving and union by size.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n), size_(n, 1) {
    std::iota(parent_.begin(), parent_.end(), 0u);
  }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }

 private:
  std::vector<std::uint32_t> parent_;
  std::vector<std::uint32_t> size_;
};

/// One directed half-edge keyed by its undirected edge, for sorting.
struct HalfEdgeKey {
  std::uint64_t key;  // (min << 32) | max
  std::uint32_t face;
  std::uint8_t corner;  // the edge runs from corner to corner + 1
};

std::vector<HalfEdgeKey> sorted_half_edges(const Mesh& mesh) {
  std::vector<HalfEdgeKey> h;
  h.reserve(3 * mesh.faces.size());
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint64_t a = t[k];
      const std::uint64_t b = t[(k + 1) % 3];
      h.push_back({(std::min(a, b) << 32) | std::max(a, b), f, k});
    }
  }
  std::sort(h.begin(), h.end(), [](const HalfEdgeKey& x, const HalfEdgeKey& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  return h;
}

template <typename Fn>
void for_each_edge_group(const std::vector<HalfEdgeKey>& h, Fn&& fn) {
  for (std::size_t i = 0; i < h.size();) {
    std::size_t j = i + 1;
    while (j < h.size() && h[j].key == h[i].key) ++j;
    fn(i, j);
    i = j;
  }
}

}  // namespace

std::vector<Edge> unique_edges(const Mesh& mesh) {
  const std::vector<HalfEdgeKey> h = sorted_half_edges(mesh);
  std::vector<Edge> edges;
  edges.reserve(h.size() / 2 + 1);
  for_each_edge_group(h, [&](std::size_t i, std::size_t j) {
    edges.push_back({static_cast<std::uint32_t>(h[i].key >> 32),
                     static_cast<std::uint32_t>(h[i].key & 0xffffffffu), static_cast<std::uint32_t>(j - i)});
  });
  return edges;
}

namespace {

/// Labels 0..count-1 (in order of first appearance) of the components of the
/// triangles `tris` over `n` indices, joined through shared indices.
std::vector<std::uint32_t> index_components(const std::vector<Tri>& tris, std::size_t n, std::size_t* count) {
  DisjointSets sets(n);
  for (const Tri& t : tris) {
    sets.unite(t[0], t[1]);
    sets.unite(t[1], t[2]);
  }
  std::vector<std::uint32_t> label_of_root(n, UINT32_MAX);
  std::vector<std::uint32_t> labels(tris.size());
  std::uint32_t next = 0;
  for (std::size_t f = 0; f < tris.size(); ++f) {
    std::uint32_t& l = label_of_root[sets.find(tris[f][0])];
    if (l == UINT32_MAX) l = next++;
    labels[f] = l;
  }
  if (count) *count = next;
  return labels;
}

}  // namespace

std::vector<std::uint32_t> face_components(const Mesh& mesh, std::size_t* count) {
  return index_components(mesh.faces, mesh.positions.size(), count);
}

std::vector<std::uint32_t> face_uv_charts(const Mesh& mesh, std::size_t* count) {
  if (!mesh.has_uvs() || mesh.uv_faces.size() != mesh.faces.size()) {
    if (count) *count = 0;
    return {};
  }
  return index_components(mesh.uv_faces, mesh.uvs.size(), count);
}

TopologyReport analyze_topology(const Mesh& mesh) {
  TopologyReport r;
  r.vertices = mesh.positions.size();
  r.faces = mesh.faces.size();
  const std::vector<HalfEdgeKey> h = sorted_half_edges(mesh);

  // Corners (3f + k) around a vertex are joined across each manifold edge; a
  // vertex whose corners fall into more than one set is a non-manifold vertex
  // (several fans meeting at a point, or faces glued along a non-manifold edge).
  DisjointSets corners(3 * mesh.faces.size());
  const bool with_uv = !mesh.uvs.empty() && mesh.uv_faces.size() == mesh.faces.size();
  for_each_edge_group(h, [&](std::size_t i, std::size_t j) {
    ++r.edges;
    const std::size_t n = j - i;
    if (n == 1) ++r.boundary_edges;
    if (n >= 3) ++r.non_manifold_edges;
    if (n != 2) return;
    const HalfEdgeKey& a = h[i];
    const HalfEdgeKey& b = h[i + 1];
    const Tri& ta = mesh.faces[a.face];
    const Tri& tb = mesh.faces[b.face];
    const std::uint32_t u = ta[a.corner];
    const std::uint32_t w = ta[(a.corner + 1) % 3];
    auto corner_of = [&](const Tri& t, std::uint32_t face, std::uint32_t v) {
      const std::uint32_t k = t[0] == v ? 0u : (t[1] == v ? 1u : 2u);
      return 3 * face + k;
    };
    corners.unite(corner_of(ta, a.face, u), corner_of(tb, b.face, u));
    corners.unite(corner_of(ta, a.face, w), corner_of(tb, b.face, w));
    if (with_uv) {
      const std::uint32_t ua = mesh.uv_faces[a.face][corner_of(ta, a.face, u) % 3];
      const std::uint32_t wa = mesh.uv_faces[a.face][corner_of(ta, a.face, w) % 3];
      const std::uint32_t ub = mesh.uv_faces[b.face][corner_of(tb, b.face, u) % 3];
      const std::uint32_t wb = mesh.uv_faces[b.face][corner_of(tb, b.face, w) % 3];
      if (ua != ub || wa != wb) ++r.uv_seam_edges;
    }
  });

  std::vector<std::uint32_t> first_root(mesh.positions.size(), UINT32_MAX);
  std::vector<std::uint8_t> counted(mesh.positions.size(), 0);
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.faces[f][k];
      const std::uint32_t root = corners.find(3 * f + k);
      if (first_root[v] == UINT32_MAX) {
        first_root[v] = root;
      } else if (first_root[v] != root && !counted[v]) {
        counted[v] = 1;
        ++r.non_manifold_vertices;
      }
    }
  }
  std::size_t used = 0;
  for (std::uint32_t root : first_root) used += root != UINT32_MAX;
  r.isolated_vertices = r.vertices - used;
  face_components(mesh, &r.components);

  if (with_uv) face_uv_charts(mesh, &r.uv_charts);

  // A face is degenerate when its height is below 1e-6 of its longest edge.
  for (const Tri& t : mesh.faces) {
    const Vec3& a = mesh.positions[t[0]];
    const Vec3 e0 = mesh.positions[t[1]] - a;
    const Vec3 e1 = mesh.positions[t[2]] - a;
    const double longest = std::max({e0.squaredNorm(), e1.squaredNorm(), (e1 - e0).squaredNorm()});
    if (e0.cross(e1).norm() <= 1e-6 * longest || longest == 0.0) ++r.degenerate_faces;
  }
  r.euler_characteristic = static_cast<long>(used) - static_cast<long>(r.edges) + static_cast<long>(r.faces);
  return r;
}

VertexFaces vertex_faces(const Mesh& m) {
  const std::size_t nv = m.positions.size();
  auto valid = [nv](const Tri& t) { return t[0] < nv && t[1] < nv && t[2] < nv; };
  VertexFaces out;
  out.first.assign(nv + 1, 0);
  for (const Tri& t : m.faces) {
    if (!valid(t)) continue;
    for (const std::uint32_t v : t) ++out.first[v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) out.first[v + 1] += out.first[v];
  out.face.resize(out.first.back());
  std::vector<std::uint32_t> fill(out.first.begin(), out.first.end() - 1);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    if (!valid(m.faces[f])) continue;
    for (const std::uint32_t v : m.faces[f]) out.face[fill[v]++] = static_cast<std::uint32_t>(f);
  }
  return out;
}

VertexAdjacency vertex_adjacency(const Mesh& m) {
  VertexAdjacency g;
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

VertexPatch largest_marked_patch(const Mesh& mesh, const std::vector<bool>& marked) {
  const std::size_t n = mesh.positions.size();
  if (marked.size() != n) return {};
  DisjointSets sets(n);
  std::vector<double> area(n, 0.0);
  for (const Tri& f : mesh.faces) {
    if (f[0] >= n || f[1] >= n || f[2] >= n) continue;
    const double a = 0.5 * (mesh.positions[f[1]] - mesh.positions[f[0]])
                               .cross(mesh.positions[f[2]] - mesh.positions[f[0]])
                               .norm();
    for (int c = 0; c < 3; ++c) {
      area[f[c]] += a / 3.0;
      const std::uint32_t u = f[c], w = f[(c + 1) % 3];
      if (marked[u] && marked[w]) sets.unite(u, w);
    }
  }
  std::vector<VertexPatch> patch(n);
  VertexPatch best;
  for (std::size_t v = 0; v < n; ++v) {
    if (!marked[v]) continue;
    VertexPatch& p = patch[sets.find(static_cast<std::uint32_t>(v))];
    ++p.vertices;
    p.area += area[v];
    if (p.area > best.area || (p.area == best.area && p.vertices > best.vertices)) best = p;
  }
  return best;
}

namespace {

/// What cutting `region` (flags per face) out of `faces` (one component) and capping its
/// rim loops costs the component in genus: (2 - 2 pieces left - Euler(region) + rim loops) / 2,
/// or -1 when the region meets the mesh's boundary or a non-manifold edge.
struct CutScratch {
  std::vector<std::uint32_t> mark;  // per face: the stamp of the last pass that reached it
  std::vector<std::uint32_t> id;    // per vertex: its index in the region, or none
  std::vector<std::uint32_t> used;  // the vertices given an index
  std::uint32_t stamp = 0;
};

long genus_cut(const Mesh& mesh, const std::vector<std::uint32_t>& across,
               const std::vector<std::uint32_t>& faces, const std::vector<std::uint32_t>& region,
               const std::vector<std::uint8_t>& in_region, CutScratch& scratch) {
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  long rim = 0;
  std::vector<std::uint32_t>& id = scratch.id;
  std::vector<std::uint32_t>& used = scratch.used;
  used.clear();
  const auto index = [&](std::uint32_t v) {
    if (id[v] == kNone) {
      id[v] = static_cast<std::uint32_t>(used.size());
      used.push_back(v);
    }
    return id[v];
  };
  std::vector<std::pair<std::uint32_t, std::uint32_t>> rim_edges;
  bool open = false;
  for (std::size_t r = 0; r < region.size() && !open; ++r) {
    const std::uint32_t f = region[r];
    const Tri& t = mesh.faces[f];
    for (int k = 0; k < 3 && !open; ++k) {
      const std::uint32_t g = across[3 * f + k];
      open = g == kNone;
      if (open) continue;
      const std::uint32_t a = index(t[k]);
      if (in_region[g]) continue;
      ++rim;
      rim_edges.emplace_back(a, index(t[(k + 1) % 3]));
    }
  }
  const std::size_t nv = used.size();
  for (std::uint32_t v : used) id[v] = kNone;
  if (open) return -1;
  const long nf = static_cast<long>(region.size());
  const long euler = static_cast<long>(nv) - (3 * nf + rim) / 2 + nf;
  DisjointSets sets(nv);
  std::vector<std::uint8_t> on_rim(nv, 0);
  for (const auto& [a, b] : rim_edges) {
    sets.unite(a, b);
    on_rim[a] = on_rim[b] = 1;
  }
  long loops = 0;
  for (std::uint32_t i = 0; i < nv; ++i) loops += on_rim[i] && sets.find(i) == i;
  if (euler == 1 && loops == 1) return 0;  // a disk
  // The pieces of the rest (faces through edges).
  std::vector<std::uint32_t>& mark = scratch.mark;
  const std::uint32_t stamp = ++scratch.stamp;
  long pieces = 0;
  std::vector<std::uint32_t> stack;
  for (std::uint32_t f0 : faces) {
    if (in_region[f0] || mark[f0] == stamp) continue;
    ++pieces;
    mark[f0] = stamp;
    stack.assign(1, f0);
    while (!stack.empty()) {
      const std::uint32_t f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t g = across[3 * f + k];
        if (g != kNone && !in_region[g] && mark[g] != stamp) {
          mark[g] = stamp;
          stack.push_back(g);
        }
      }
    }
  }
  return std::max(0L, (2 - 2 * pieces - euler + loops) / 2);
}

/// `small_handles` on components already labelled (`face_components`: `label`, `count`).
std::vector<long> small_handles_of(const Mesh& mesh, const std::vector<std::uint32_t>& label,
                                   std::size_t count, double loop) {
  std::vector<long> handles(count, 0);
  const std::size_t n = mesh.positions.size();
  const std::size_t nf = mesh.faces.size();
  if (count == 0 || !(loop > 0)) return handles;
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  // The face across each edge (kNone on the boundary and at non-manifold edges).
  std::vector<std::uint32_t> across(3 * nf, kNone);
  const std::vector<HalfEdgeKey> h = sorted_half_edges(mesh);
  for_each_edge_group(h, [&](std::size_t i, std::size_t j) {
    if (j - i != 2) return;
    across[3 * h[i].face + h[i].corner] = h[i + 1].face;
    across[3 * h[i + 1].face + h[i + 1].corner] = h[i].face;
  });
  std::vector<std::vector<std::uint32_t>> part_faces(count);
  for (std::uint32_t f = 0; f < nf; ++f)
    if (label[f] < count) part_faces[label[f]].push_back(f);
  const VertexAdjacency adj = vertex_adjacency(mesh);
  const VertexFaces around = vertex_faces(mesh);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(n, inf);
  std::vector<std::uint8_t> covered(n, 0), in_ball(nf, 0), in_union(nf, 0);
  std::vector<std::uint32_t> touched, ball;
  CutScratch scratch;
  scratch.mark.assign(nf, 0);
  scratch.id.assign(n, kNone);
  std::vector<std::vector<std::uint32_t>> cut(count);  // per component, the balls with handles
  using Item = std::pair<double, std::uint32_t>;
  for (std::uint32_t seed = 0; seed < n; ++seed) {
    if (covered[seed] || around.first[seed] == around.first[seed + 1]) continue;
    // The ball: edge-graph distances up to `loop`; seeds `loop` / 2 apart.
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    dist[seed] = 0.0;
    touched.assign(1, seed);
    queue.push({0.0, seed});
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist[v]) continue;
      if (d <= 0.5 * loop) covered[v] = 1;
      for (std::uint32_t k = adj.first[v]; k < adj.first[v + 1]; ++k) {
        const std::uint32_t w = adj.next[k];
        const double dw = d + adj.length[k];
        if (dw > loop || dw >= dist[w]) continue;
        if (dist[w] == inf) touched.push_back(w);
        dist[w] = dw;
        queue.push({dw, w});
      }
    }
    ball.clear();
    for (std::uint32_t v : touched)
      for (std::uint32_t k = around.first[v]; k < around.first[v + 1]; ++k) {
        const std::uint32_t f = around.face[k];
        const Tri& t = mesh.faces[f];
        if (!in_ball[f] && dist[t[0]] < inf && dist[t[1]] < inf && dist[t[2]] < inf) {
          in_ball[f] = 1;
          ball.push_back(f);
        }
      }
    if (!ball.empty()) {
      const std::uint32_t part = label[ball.front()];
      if (genus_cut(mesh, across, part_faces[part], ball, in_ball, scratch) > 0)
        for (std::uint32_t f : ball)
          if (!in_union[f]) {
            in_union[f] = 1;
            cut[part].push_back(f);
          }
    }
    for (std::uint32_t f : ball) in_ball[f] = 0;
    for (std::uint32_t v : touched) dist[v] = inf;
  }
  // All the balls with handles cut out at once: overlapping balls round one bridge count it once.
  for (std::size_t c = 0; c < count; ++c)
    if (!cut[c].empty())
      handles[c] = std::max(0L, genus_cut(mesh, across, part_faces[c], cut[c], in_union, scratch));
  return handles;
}

}  // namespace

TopologySignature topology_signature(const Mesh& mesh, const TopologySignatureOptions& options) {
  TopologySignature sig;
  const std::size_t n = mesh.positions.size();
  std::size_t count = 0;
  const std::vector<std::uint32_t> label = face_components(mesh, &count);
  if (count == 0) return sig;
  // Per component: area, faces, used vertices, edges, and the boundary edges' loops.
  std::vector<double> area(count, 0.0);
  std::vector<long> faces(count, 0), vertices(count, 0), edges(count, 0);
  std::vector<std::uint32_t> component_of(n, UINT32_MAX);
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    if (t[0] >= n || t[1] >= n || t[2] >= n) continue;
    const double a = 0.5 * (mesh.positions[t[1]] - mesh.positions[t[0]])
                               .cross(mesh.positions[t[2]] - mesh.positions[t[0]])
                               .norm();
    area[label[f]] += a;
    total += a;
    ++faces[label[f]];
    for (std::uint32_t v : t) component_of[v] = label[f];
  }
  for (std::size_t v = 0; v < n; ++v)
    if (component_of[v] != UINT32_MAX) ++vertices[component_of[v]];
  DisjointSets loops(n);
  std::vector<std::uint8_t> on_boundary(n, 0);
  for (const Edge& e : unique_edges(mesh)) {
    if (component_of[e.v0] == UINT32_MAX) continue;
    ++edges[component_of[e.v0]];
    if (e.face_count == 1) {
      loops.unite(e.v0, e.v1);
      on_boundary[e.v0] = on_boundary[e.v1] = 1;
    }
  }
  // A loop's length in edges: its boundary vertices (each has two boundary edges on a simple loop).
  std::vector<std::size_t> loop_vertices(n, 0);
  for (std::size_t v = 0; v < n; ++v)
    if (on_boundary[v]) ++loop_vertices[loops.find(static_cast<std::uint32_t>(v))];
  // Short loops are capped (each cap, one face, adds 1 to the Euler characteristic).
  std::vector<std::size_t> component_loops(count, 0);
  std::vector<long> capped(count, 0);
  for (std::size_t v = 0; v < n; ++v) {
    if (!on_boundary[v] || loops.find(static_cast<std::uint32_t>(v)) != v) continue;
    if (loop_vertices[v] >= options.min_loop_edges)
      ++component_loops[component_of[v]];
    else
      ++capped[component_of[v]];
  }
  std::vector<long> handles(count, 0);
  if (options.min_handle_loop > 0)
    handles = small_handles_of(mesh, label, count, options.min_handle_loop * bounding_box(mesh).diagonal());
  for (std::size_t c = 0; c < count; ++c) {
    if (area[c] < options.min_component_share * total) continue;
    sig.parts.push_back({vertices[c] - edges[c] + faces[c] + capped[c] + 2 * handles[c], component_loops[c]});
  }
  std::sort(sig.parts.begin(), sig.parts.end());
  return sig;
}

std::vector<long> small_handles(const Mesh& mesh, double loop) {
  std::size_t count = 0;
  const std::vector<std::uint32_t> label = face_components(mesh, &count);
  return small_handles_of(mesh, label, count, loop);
}

}  // namespace tempomesh
