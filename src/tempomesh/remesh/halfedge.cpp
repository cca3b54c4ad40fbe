#include "tempomesh/remesh/detail/halfedge.h"

#include <algorithm>
#include <string>

namespace tempomesh {

using Vertex = HalfedgeMesh::Vertex;
using Face = HalfedgeMesh::Face;
using Halfedge = HalfedgeMesh::Halfedge;

HalfedgeMesh::HalfedgeMesh(const std::vector<Vec3>& positions, const std::vector<Tri>& faces) {
  pos_.vector() = positions;
  vert_.reserve(3 * faces.size());
  origin_.reserve(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Tri& t = faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      ++repairs_.faces_dropped;
      continue;
    }
    for (const std::uint32_t v : t) vert_.push_back(Vertex(v));
    origin_.push_back(static_cast<std::uint32_t>(f));
  }
  const std::size_t nh = vert_.size();
  opp_.assign(nh, Halfedge());
  hflag_.assign(nh, 0);
  // Outgoing half-edges per vertex (counting sort).
  std::vector<std::uint32_t> first(pos_.size() + 1, 0);
  std::vector<Halfedge> incident(nh);
  for (const Halfedge h : halfedges()) ++first[vert_[h].idx() + 1];
  for (std::size_t v = 0; v < pos_.size(); ++v) first[v + 1] += first[v];
  for (const Halfedge h : halfedges()) incident[first[vert_[h].idx()]++] = h;
  for (std::size_t v = pos_.size(); v > 0; --v)
    first[v] = first[v - 1];  // the fill moved each start to the next one's
  first[0] = 0;
  // Pair half-edges: an edge is two half-edges of opposite directions and no third one.
  for (const Halfedge h : halfedges()) {
    if (opp_[h].valid()) continue;
    const Vertex a = vert_[h], b = vert_[next(h)];
    Halfedge reverse, lowest = h;
    std::uint32_t n_reverse = 0, n_same = 0;
    for (std::uint32_t i = first[b.idx()]; i < first[b.idx() + 1]; ++i) {
      const Halfedge g = incident[i];
      if (vert_[next(g)] == a) {
        reverse = g;
        ++n_reverse;
        lowest = std::min(lowest, g);
      }
    }
    for (std::uint32_t i = first[a.idx()]; i < first[a.idx() + 1]; ++i) {
      const Halfedge g = incident[i];
      if (g != h && vert_[next(g)] == b) {
        ++n_same;
        lowest = std::min(lowest, g);
      }
    }
    if (n_reverse == 1 && n_same == 0)
      link(h, reverse);
    else if (n_reverse + n_same > 0 && lowest == h)
      ++repairs_.non_manifold_edges;  // counted once, at its lowest half-edge
  }
  // Vertices: one per fan of faces; extra fans get copies of the vertex.
  out_.assign(pos_.size(), Halfedge());
  IndexedVector<Halfedge, std::uint8_t> seen(nh, 0);
  const std::size_t n_input = pos_.size();
  for (std::uint32_t input = 0; input < n_input; ++input) {
    const Vertex v(input);
    for (std::uint32_t i = first[input]; i < first[input + 1]; ++i) {
      const Halfedge h = incident[i];
      if (seen[h]) continue;
      Vertex w = v;
      if (out_[v].valid()) {
        w = pos_.next_index();
        pos_.push_back(pos_[v]);
        out_.push_back(Halfedge());
        ++repairs_.vertices_split;
      }
      out_[w] = h;
      for_each_outgoing(w, [&](Halfedge g) {
        seen[g] = 1;
        vert_[g] = w;
      });
    }
  }
  vflag_.assign(pos_.size(), 0);
  mark_.assign(pos_.size(), 0);
  tag_.assign(pos_.size(), kNoTag);
  for (const Halfedge h : halfedges()) {
    if (!opp_[h].valid()) {
      vflag_[vert_[h]] |= kBoundaryVertex;
      vflag_[vert_[next(h)]] |= kBoundaryVertex;
    }
  }
  for (const Halfedge h : out_.vector()) live_vertices_ += h.valid();
  live_faces_ = nh / 3;
}

int HalfedgeMesh::valence(Vertex v) const {
  int n = 0;
  for_each_outgoing(v, [&](Halfedge) { ++n; });
  return n + (is_boundary_vertex(v) ? 1 : 0);
}

void HalfedgeMesh::set_feature(Halfedge h, bool on) {
  hflag_[h] = on ? 1 : 0;
  if (opp_[h].valid()) hflag_[opp_[h]] = hflag_[h];
}

Halfedge HalfedgeMesh::find_halfedge(Vertex a, Vertex b) const {
  Halfedge found;
  for_each_outgoing(a, [&](Halfedge h) {
    if (to(h) == b) found = h;
  });
  return found;
}

Face HalfedgeMesh::add_face(Vertex a, Vertex b, Vertex c, std::uint32_t origin) {
  const Face f(static_cast<std::uint32_t>(face_slots()));
  for (const Vertex v : {a, b, c}) {
    vert_.push_back(v);
    opp_.push_back(Halfedge());
    hflag_.push_back(0);
  }
  origin_.push_back(origin);
  ++live_faces_;
  return f;
}

void HalfedgeMesh::hand_over(Halfedge old_h, Halfedge new_h) {
  link(new_h, opp_[old_h]);
  hflag_[new_h] = hflag_[old_h];
  hflag_[old_h] = 0;
}

Vertex HalfedgeMesh::split(Halfedge h, const Vec3& p) {
  const Vertex b = to(h);
  const Halfedge n = next(h), pr = prev(h);
  const Vertex c = from(pr);
  const Halfedge o = opp_[h];
  const Vertex m = pos_.next_index();
  pos_.push_back(p);
  out_.push_back(Halfedge());
  vflag_.push_back(o.valid() ? 0 : kBoundaryVertex);
  mark_.push_back(0);
  tag_.push_back(tag_[from(h)]);
  ++live_vertices_;
  const std::uint8_t edge_flag = hflag_[h];
  // h's face (a, b, c) becomes (a, m, c); the new face is (m, b, c).
  const Face f0 = add_face(m, b, c, origin_[face(h)]);
  const Halfedge g0 = halfedge(f0, 0), g0_bc = halfedge(f0, 1), g0_cm = halfedge(f0, 2);
  vert_[n] = m;
  hand_over(n, g0_bc);     // b -> c moves to the new face
  link(n, g0_cm);          // m -> c against c -> m
  hflag_[g0] = edge_flag;  // m -> b
  out_[m] = n;
  out_[b] = g0_bc;
  if (o.valid()) {
    // The opposite face (b, a, d) becomes (m, a, d); the new face is (b, m, d).
    const Halfedge op = prev(o);
    const Vertex d = from(op);
    const Face f1 = add_face(b, m, d, origin_[face(o)]);
    const Halfedge g1 = halfedge(f1, 0), g1_md = halfedge(f1, 1), g1_db = halfedge(f1, 2);
    vert_[o] = m;
    hand_over(op, g1_db);    // d -> b moves to the new face
    link(op, g1_md);         // d -> m against m -> d
    hflag_[g1] = edge_flag;  // b -> m
    link(g0, g1);
  }
  return m;
}

bool HalfedgeMesh::collapse_is_topologically_ok(Halfedge h) {
  const Vertex v0 = from(h), v1 = to(h);
  const Halfedge o = opp_[h];
  const Vertex c = from(prev(h));
  if (!opp_[next(h)].valid() && !opp_[prev(h)].valid()) return false;  // an ear: its tip would dangle
  Vertex d;
  if (o.valid()) {
    if (is_boundary_vertex(v0) && is_boundary_vertex(v1)) return false;  // would pinch two boundary stretches
    if (!opp_[next(o)].valid() && !opp_[prev(o)].valid()) return false;
    d = from(prev(o));
    if (c == d) return false;
  }
  // c and d lose an edge: they must keep three (interior) or two (boundary).
  if (valence(c) <= (is_boundary_vertex(c) ? 2 : 3)) return false;
  if (d.valid() && valence(d) <= (is_boundary_vertex(d) ? 2 : 3)) return false;
  // Link condition: the common neighbours of v0 and v1 are exactly the tips of h's faces.
  stamp_ += 2;
  if (stamp_ < 2) {  // wrapped around
    mark_.assign(mark_.size(), 0);
    stamp_ = 2;
  }
  const std::uint32_t s = stamp_;
  for_each_neighbor(v0, [&](Vertex w) { mark_[w] = s; });
  int common = 0;
  for_each_neighbor(v1, [&](Vertex w) {
    if (mark_[w] == s) {
      ++common;
      mark_[w] = s + 1;
    }
  });
  return common == (o.valid() ? 2 : 1);
}

void HalfedgeMesh::collapse(Halfedge h) {
  const Vertex v0 = from(h), v1 = to(h);
  const Halfedge o = opp_[h];
  // Everything leaving v0 now leaves v1.
  for_each_outgoing(v0, [&](Halfedge g) { vert_[g] = v1; });
  vflag_[v1] |= static_cast<std::uint8_t>(vflag_[v0] & kBoundaryVertex);
  auto close_face = [&](Halfedge g) {
    // g's face dies; x is its corner off the edge. Its two other edges fold
    // into one: their partners a (x -> v1) and b (v1 -> x) become opposites.
    const Halfedge n = next(g), p = prev(g);
    const Vertex x = from(p);
    const Halfedge a = opp_[n], b = opp_[p];
    const std::uint8_t flag = hflag_[n] | hflag_[p];
    link(a, b);
    if (a.valid()) hflag_[a] = flag;
    if (b.valid()) hflag_[b] = flag;
    out_[x] = a.valid() ? a : next(b);
    out_[v1] = b.valid() ? b : next(a);
    const Face f = face(g);
    for (std::uint32_t k = 0; k < 3; ++k) {
      vert_[halfedge(f, k)] = Vertex();
      opp_[halfedge(f, k)] = Halfedge();
      hflag_[halfedge(f, k)] = 0;
    }
    --live_faces_;
  };
  close_face(h);
  if (o.valid()) close_face(o);  // (v1, v0, d): the same fold seen from the other side
  out_[v0] = Halfedge();
  --live_vertices_;
}

bool HalfedgeMesh::flip_is_topologically_ok(Halfedge h) const {
  const Halfedge o = opp_[h];
  if (!o.valid()) return false;
  const Vertex a = from(h), b = to(h), c = from(prev(h)), d = from(prev(o));
  if (c == d) return false;
  if (valence(a) <= (is_boundary_vertex(a) ? 2 : 3) || valence(b) <= (is_boundary_vertex(b) ? 2 : 3))
    return false;
  return !find_halfedge(c, d).valid();
}

void HalfedgeMesh::flip(Halfedge h) {
  const Halfedge o = opp_[h];
  const Halfedge n0 = next(h), p0 = prev(h), n1 = next(o), p1 = prev(o);
  const Vertex a = from(h), b = to(h), c = from(p0), d = from(p1);
  const Halfedge o_ca = opp_[p0], o_ad = opp_[n1], o_db = opp_[p1], o_bc = opp_[n0];
  const std::uint8_t f_ca = hflag_[p0], f_ad = hflag_[n1], f_db = hflag_[p1], f_bc = hflag_[n0];
  // h's face: (d, c, a); o's face: (c, d, b).
  vert_[h] = d;
  vert_[n0] = c;
  vert_[p0] = a;
  vert_[o] = c;
  vert_[n1] = d;
  vert_[p1] = b;
  link(n0, o_ca);
  link(p0, o_ad);
  link(n1, o_db);
  link(p1, o_bc);
  hflag_[h] = hflag_[o] = 0;
  hflag_[n0] = f_ca;
  hflag_[p0] = f_ad;
  hflag_[n1] = f_db;
  hflag_[p1] = f_bc;
  out_[a] = p0;
  out_[b] = p1;
  out_[c] = n0;
  out_[d] = n1;
}

void HalfedgeMesh::reserve(std::size_t extra_vertices, std::size_t extra_faces) {
  const std::size_t nv = pos_.size() + extra_vertices, nh = vert_.size() + 3 * extra_faces;
  out_.reserve(nv);
  tag_.reserve(nv);
  mark_.reserve(nv);
  pos_.reserve(nv);
  vflag_.reserve(nv);
  vert_.reserve(nh);
  opp_.reserve(nh);
  hflag_.reserve(nh);
  origin_.reserve(nh / 3);
}

void HalfedgeMesh::compact() {
  IndexedVector<Vertex, Vertex> vmap(pos_.size());
  IndexedVector<Face, Face> fmap(face_slots());
  std::uint32_t nv = 0, nf = 0;
  for (const Vertex v : vertices()) {
    if (out_[v].valid()) vmap[v] = Vertex(nv++);
  }
  for (const Face f : faces()) {
    if (face_alive(f)) fmap[f] = Face(nf++);
  }
  auto hmap = [&](Halfedge h) { return h.valid() ? halfedge(fmap[face(h)], corner(h)) : Halfedge(); };
  for (const Vertex v : vertices()) {
    if (!vmap[v].valid()) continue;
    pos_[vmap[v]] = pos_[v];
    out_[vmap[v]] = hmap(out_[v]);
    vflag_[vmap[v]] = vflag_[v];
    tag_[vmap[v]] = tag_[v];
  }
  for (const Face f : faces()) {
    if (!fmap[f].valid()) continue;
    const Face g = fmap[f];
    for (std::uint32_t k = 0; k < 3; ++k) {
      vert_[halfedge(g, k)] = vmap[vert_[halfedge(f, k)]];
      opp_[halfedge(g, k)] = hmap(opp_[halfedge(f, k)]);
      hflag_[halfedge(g, k)] = hflag_[halfedge(f, k)];
    }
    origin_[g] = origin_[f];
  }
  pos_.resize(nv);
  out_.resize(nv);
  vflag_.resize(nv);
  tag_.resize(nv);
  mark_.assign(nv, 0);
  stamp_ = 0;
  vert_.resize(3 * std::size_t{nf});
  opp_.resize(3 * std::size_t{nf});
  hflag_.resize(3 * std::size_t{nf});
  origin_.resize(nf);
}

Mesh HalfedgeMesh::to_mesh() const {
  Mesh m;
  IndexedVector<Vertex, std::uint32_t> vmap(pos_.size(), 0);
  for (const Vertex v : vertices()) {
    if (!out_[v].valid()) continue;
    vmap[v] = static_cast<std::uint32_t>(m.positions.size());
    m.positions.push_back(pos_[v]);
  }
  m.faces.reserve(live_faces_);
  for (const Face f : faces()) {
    if (!face_alive(f)) continue;
    m.faces.push_back(
        {vmap[vert_[halfedge(f, 0)]], vmap[vert_[halfedge(f, 1)]], vmap[vert_[halfedge(f, 2)]]});
  }
  return m;
}

std::string HalfedgeMesh::check() const {
  auto where = [](const char* what, std::size_t i) { return std::string(what) + " " + std::to_string(i); };
  std::size_t faces_seen = 0;
  for (const Halfedge h : halfedges()) {
    if (!vert_[h].valid()) continue;
    if (corner(h) == 0) ++faces_seen;
    const Vertex v = vert_[h];
    if (v.idx() >= pos_.size() || !out_[v].valid()) return where("half-edge leaves a dead vertex:", h.idx());
    if (v == to(h)) return where("half-edge is a loop:", h.idx());
    const Halfedge o = opp_[h];
    if (!o.valid()) {
      if (!is_boundary_vertex(v) || !is_boundary_vertex(to(h)))
        return where("boundary half-edge at a vertex not marked boundary:", h.idx());
      continue;
    }
    if (o.idx() >= vert_.size() || !vert_[o].valid()) return where("opposite is dead:", h.idx());
    if (opp_[o] != h) return where("opposite is not symmetric:", h.idx());
    if (from(o) != to(h) || to(o) != from(h)) return where("opposite does not run backwards:", h.idx());
    if (hflag_[o] != hflag_[h]) return where("feature flag differs from the opposite's:", h.idx());
  }
  if (faces_seen != live_faces_) return "live face count is off";
  std::size_t visited = 0, vertices_seen = 0;
  for (const Vertex v : vertices()) {
    if (!out_[v].valid()) continue;
    ++vertices_seen;
    if (out_[v].idx() >= vert_.size() || vert_[out_[v]] != v)
      return where("out half-edge does not leave its vertex:", v.idx());
    bool ok = true, boundary = false;
    std::size_t n = 0;
    for_each_outgoing(v, [&](Halfedge h) {
      ok = ok && vert_[h] == v && ++n <= vert_.size();
      boundary = boundary || !opp_[h].valid() || !opp_[prev(h)].valid();
    });
    if (!ok) return where("fan walks off its vertex:", v.idx());
    if (boundary != is_boundary_vertex(v)) return where("boundary flag is wrong at vertex", v.idx());
    visited += n;
  }
  if (vertices_seen != live_vertices_) return "live vertex count is off";
  if (visited != 3 * faces_seen) return "a vertex has several fans (non-manifold)";
  return {};
}

}  // namespace tempomesh
