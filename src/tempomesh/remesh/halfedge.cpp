#include "tempomesh/remesh/detail/halfedge.h"

#include <algorithm>
#include <string>

namespace tempomesh {

HalfedgeMesh::HalfedgeMesh(const std::vector<Vec3>& positions, const std::vector<Tri>& faces)
    : pos_(positions) {
  vert_.reserve(3 * faces.size());
  origin_.reserve(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Tri& t = faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      ++repairs_.faces_dropped;
      continue;
    }
    vert_.insert(vert_.end(), {t[0], t[1], t[2]});
    origin_.push_back(static_cast<std::uint32_t>(f));
  }
  const auto nh = static_cast<std::uint32_t>(vert_.size());
  opp_.assign(nh, kNone);
  hflag_.assign(nh, 0);
  // Outgoing half-edges per vertex (counting sort).
  std::vector<std::uint32_t> first(pos_.size() + 1, 0), incident(nh);
  for (std::uint32_t h = 0; h < nh; ++h) ++first[vert_[h] + 1];
  for (std::size_t v = 0; v < pos_.size(); ++v) first[v + 1] += first[v];
  for (std::uint32_t h = 0; h < nh; ++h) incident[first[vert_[h]]++] = h;
  for (std::size_t v = pos_.size(); v > 0; --v)
    first[v] = first[v - 1];  // the fill moved each start to the next one's
  first[0] = 0;
  // Pair half-edges: an edge is two half-edges of opposite directions and no third one.
  for (std::uint32_t h = 0; h < nh; ++h) {
    if (opp_[h] != kNone) continue;
    const std::uint32_t a = vert_[h], b = vert_[next(h)];
    std::uint32_t reverse = kNone, n_reverse = 0, n_same = 0, lowest = h;
    for (std::uint32_t i = first[b]; i < first[b + 1]; ++i) {
      const std::uint32_t g = incident[i];
      if (vert_[next(g)] == a) {
        reverse = g;
        ++n_reverse;
        lowest = std::min(lowest, g);
      }
    }
    for (std::uint32_t i = first[a]; i < first[a + 1]; ++i) {
      const std::uint32_t g = incident[i];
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
  out_.assign(pos_.size(), kNone);
  std::vector<std::uint8_t> seen(nh, 0);
  const std::size_t n_input = pos_.size();
  for (std::size_t v = 0; v < n_input; ++v) {
    for (std::uint32_t i = first[v]; i < first[v + 1]; ++i) {
      const std::uint32_t h = incident[i];
      if (seen[h]) continue;
      std::uint32_t w = static_cast<std::uint32_t>(v);
      if (out_[v] != kNone) {
        w = static_cast<std::uint32_t>(pos_.size());
        pos_.push_back(pos_[v]);
        out_.push_back(kNone);
        ++repairs_.vertices_split;
      }
      out_[w] = h;
      for_each_outgoing(w, [&](std::uint32_t g) {
        seen[g] = 1;
        vert_[g] = w;
      });
    }
  }
  vflag_.assign(pos_.size(), 0);
  mark_.assign(pos_.size(), 0);
  tag_.assign(pos_.size(), kNone);
  for (std::uint32_t h = 0; h < nh; ++h) {
    if (opp_[h] == kNone) {
      vflag_[vert_[h]] |= kBoundaryVertex;
      vflag_[vert_[next(h)]] |= kBoundaryVertex;
    }
  }
  for (std::uint32_t v : out_) live_vertices_ += v != kNone;
  live_faces_ = nh / 3;
}

int HalfedgeMesh::valence(std::uint32_t v) const {
  int n = 0;
  for_each_outgoing(v, [&](std::uint32_t) { ++n; });
  return n + (is_boundary_vertex(v) ? 1 : 0);
}

void HalfedgeMesh::set_feature(std::uint32_t h, bool on) {
  hflag_[h] = on ? 1 : 0;
  if (opp_[h] != kNone) hflag_[opp_[h]] = hflag_[h];
}

std::uint32_t HalfedgeMesh::find_halfedge(std::uint32_t a, std::uint32_t b) const {
  std::uint32_t found = kNone;
  for_each_outgoing(a, [&](std::uint32_t h) {
    if (to(h) == b) found = h;
  });
  return found;
}

std::uint32_t HalfedgeMesh::add_face(std::uint32_t a, std::uint32_t b, std::uint32_t c,
                                     std::uint32_t origin) {
  const auto f = static_cast<std::uint32_t>(vert_.size() / 3);
  vert_.insert(vert_.end(), {a, b, c});
  opp_.insert(opp_.end(), 3, kNone);
  hflag_.insert(hflag_.end(), 3, 0);
  origin_.push_back(origin);
  ++live_faces_;
  return f;
}

void HalfedgeMesh::hand_over(std::uint32_t old_h, std::uint32_t new_h) {
  link(new_h, opp_[old_h]);
  hflag_[new_h] = hflag_[old_h];
  hflag_[old_h] = 0;
}

std::uint32_t HalfedgeMesh::split(std::uint32_t h, const Vec3& p) {
  const std::uint32_t b = to(h);
  const std::uint32_t n = next(h), pr = prev(h), c = from(pr);
  const std::uint32_t o = opp_[h];
  const auto m = static_cast<std::uint32_t>(pos_.size());
  pos_.push_back(p);
  out_.push_back(kNone);
  vflag_.push_back(o == kNone ? kBoundaryVertex : 0);
  mark_.push_back(0);
  tag_.push_back(tag_[from(h)]);
  ++live_vertices_;
  const std::uint8_t edge_flag = hflag_[h];
  // h's face (a, b, c) becomes (a, m, c); the new face is (m, b, c).
  const std::uint32_t g0 = 3 * add_face(m, b, c, origin_[face(h)]);
  vert_[n] = m;
  hand_over(n, g0 + 1);    // b -> c moves to the new face
  link(n, g0 + 2);         // m -> c against c -> m
  hflag_[g0] = edge_flag;  // m -> b
  out_[m] = n;
  out_[b] = g0 + 1;
  if (o != kNone) {
    // The opposite face (b, a, d) becomes (m, a, d); the new face is (b, m, d).
    const std::uint32_t op = prev(o), d = from(op);
    const std::uint32_t g1 = 3 * add_face(b, m, d, origin_[face(o)]);
    vert_[o] = m;
    hand_over(op, g1 + 2);   // d -> b moves to the new face
    link(op, g1 + 1);        // d -> m against m -> d
    hflag_[g1] = edge_flag;  // b -> m
    link(g0, g1);
  }
  return m;
}

bool HalfedgeMesh::collapse_is_topologically_ok(std::uint32_t h) {
  const std::uint32_t v0 = from(h), v1 = to(h), o = opp_[h];
  const std::uint32_t c = from(prev(h));
  if (opp_[next(h)] == kNone && opp_[prev(h)] == kNone) return false;  // an ear: its tip would dangle
  std::uint32_t d = kNone;
  if (o != kNone) {
    if (is_boundary_vertex(v0) && is_boundary_vertex(v1)) return false;  // would pinch two boundary stretches
    if (opp_[next(o)] == kNone && opp_[prev(o)] == kNone) return false;
    d = from(prev(o));
    if (c == d) return false;
  }
  // c and d lose an edge: they must keep three (interior) or two (boundary).
  if (valence(c) <= (is_boundary_vertex(c) ? 2 : 3)) return false;
  if (d != kNone && valence(d) <= (is_boundary_vertex(d) ? 2 : 3)) return false;
  // Link condition: the common neighbours of v0 and v1 are exactly the tips of h's faces.
  stamp_ += 2;
  if (stamp_ < 2) {  // wrapped around
    std::fill(mark_.begin(), mark_.end(), 0);
    stamp_ = 2;
  }
  const std::uint32_t s = stamp_;
  for_each_neighbor(v0, [&](std::uint32_t w) { mark_[w] = s; });
  int common = 0;
  for_each_neighbor(v1, [&](std::uint32_t w) {
    if (mark_[w] == s) {
      ++common;
      mark_[w] = s + 1;
    }
  });
  return common == (o == kNone ? 1 : 2);
}

void HalfedgeMesh::collapse(std::uint32_t h) {
  const std::uint32_t v0 = from(h), v1 = to(h), o = opp_[h];
  // Everything leaving v0 now leaves v1.
  for_each_outgoing(v0, [&](std::uint32_t g) { vert_[g] = v1; });
  vflag_[v1] |= static_cast<std::uint8_t>(vflag_[v0] & kBoundaryVertex);
  auto close_face = [&](std::uint32_t g) {
    // g's face dies; x is its corner off the edge. Its two other edges fold
    // into one: their partners a (x -> v1) and b (v1 -> x) become opposites.
    const std::uint32_t n = next(g), p = prev(g), x = from(p);
    const std::uint32_t a = opp_[n], b = opp_[p];
    const std::uint8_t flag = hflag_[n] | hflag_[p];
    link(a, b);
    if (a != kNone) hflag_[a] = flag;
    if (b != kNone) hflag_[b] = flag;
    out_[x] = a != kNone ? a : next(b);
    out_[v1] = b != kNone ? b : next(a);
    const std::uint32_t f = face(g);
    for (std::uint32_t k = 3 * f; k < 3 * f + 3; ++k) {
      vert_[k] = kNone;
      opp_[k] = kNone;
      hflag_[k] = 0;
    }
    --live_faces_;
  };
  close_face(h);
  if (o != kNone) close_face(o);  // (v1, v0, d): the same fold seen from the other side
  out_[v0] = kNone;
  --live_vertices_;
}

bool HalfedgeMesh::flip_is_topologically_ok(std::uint32_t h) const {
  const std::uint32_t o = opp_[h];
  if (o == kNone) return false;
  const std::uint32_t a = from(h), b = to(h), c = from(prev(h)), d = from(prev(o));
  if (c == d) return false;
  if (valence(a) <= (is_boundary_vertex(a) ? 2 : 3) || valence(b) <= (is_boundary_vertex(b) ? 2 : 3))
    return false;
  return find_halfedge(c, d) == kNone;
}

void HalfedgeMesh::flip(std::uint32_t h) {
  const std::uint32_t o = opp_[h];
  const std::uint32_t n0 = next(h), p0 = prev(h), n1 = next(o), p1 = prev(o);
  const std::uint32_t a = from(h), b = to(h), c = from(p0), d = from(p1);
  const std::uint32_t o_ca = opp_[p0], o_ad = opp_[n1], o_db = opp_[p1], o_bc = opp_[n0];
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
  for (auto* v : {&out_, &tag_, &mark_}) v->reserve(nv);
  pos_.reserve(nv);
  vflag_.reserve(nv);
  for (auto* v : {&vert_, &opp_}) v->reserve(nh);
  hflag_.reserve(nh);
  origin_.reserve(nh / 3);
}

void HalfedgeMesh::compact() {
  std::vector<std::uint32_t> vmap(pos_.size(), kNone), fmap(vert_.size() / 3, kNone);
  std::uint32_t nv = 0, nf = 0;
  for (std::size_t v = 0; v < pos_.size(); ++v) {
    if (out_[v] != kNone) vmap[v] = nv++;
  }
  for (std::size_t f = 0; f < fmap.size(); ++f) {
    if (vert_[3 * f] != kNone) fmap[f] = nf++;
  }
  auto hmap = [&](std::uint32_t h) { return h == kNone ? kNone : 3 * fmap[h / 3] + h % 3; };
  for (std::size_t v = 0; v < pos_.size(); ++v) {
    if (vmap[v] == kNone) continue;
    pos_[vmap[v]] = pos_[v];
    out_[vmap[v]] = hmap(out_[v]);
    vflag_[vmap[v]] = vflag_[v];
    tag_[vmap[v]] = tag_[v];
  }
  for (std::size_t f = 0; f < fmap.size(); ++f) {
    if (fmap[f] == kNone) continue;
    const std::uint32_t g = fmap[f];
    for (std::uint32_t k = 0; k < 3; ++k) {
      vert_[3 * g + k] = vmap[vert_[3 * f + k]];
      opp_[3 * g + k] = hmap(opp_[3 * f + k]);
      hflag_[3 * g + k] = hflag_[3 * f + k];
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
  std::vector<std::uint32_t> vmap(pos_.size(), kNone);
  for (std::size_t v = 0; v < pos_.size(); ++v) {
    if (out_[v] == kNone) continue;
    vmap[v] = static_cast<std::uint32_t>(m.positions.size());
    m.positions.push_back(pos_[v]);
  }
  m.faces.reserve(live_faces_);
  for (std::size_t f = 0; f < vert_.size() / 3; ++f) {
    if (vert_[3 * f] == kNone) continue;
    m.faces.push_back({vmap[vert_[3 * f]], vmap[vert_[3 * f + 1]], vmap[vert_[3 * f + 2]]});
  }
  return m;
}

std::string HalfedgeMesh::check() const {
  auto where = [](const char* what, std::size_t i) { return std::string(what) + " " + std::to_string(i); };
  std::size_t faces = 0;
  for (std::uint32_t h = 0; h < vert_.size(); ++h) {
    if (vert_[h] == kNone) continue;
    if (h % 3 == 0) ++faces;
    const std::uint32_t v = vert_[h];
    if (v >= pos_.size() || out_[v] == kNone) return where("half-edge leaves a dead vertex:", h);
    if (v == to(h)) return where("half-edge is a loop:", h);
    const std::uint32_t o = opp_[h];
    if (o == kNone) {
      if (!is_boundary_vertex(v) || !is_boundary_vertex(to(h)))
        return where("boundary half-edge at a vertex not marked boundary:", h);
      continue;
    }
    if (o >= vert_.size() || vert_[o] == kNone) return where("opposite is dead:", h);
    if (opp_[o] != h) return where("opposite is not symmetric:", h);
    if (from(o) != to(h) || to(o) != from(h)) return where("opposite does not run backwards:", h);
    if (hflag_[o] != hflag_[h]) return where("feature flag differs from the opposite's:", h);
  }
  if (faces != live_faces_) return "live face count is off";
  std::size_t visited = 0, vertices = 0;
  for (std::uint32_t v = 0; v < pos_.size(); ++v) {
    if (out_[v] == kNone) continue;
    ++vertices;
    if (out_[v] >= vert_.size() || vert_[out_[v]] != v)
      return where("out half-edge does not leave its vertex:", v);
    bool ok = true, boundary = false;
    std::size_t n = 0;
    for_each_outgoing(v, [&](std::uint32_t h) {
      ok = ok && vert_[h] == v && ++n <= vert_.size();
      boundary = boundary || opp_[h] == kNone || opp_[prev(h)] == kNone;
    });
    if (!ok) return where("fan walks off its vertex:", v);
    if (boundary != is_boundary_vertex(v)) return where("boundary flag is wrong at vertex", v);
    visited += n;
  }
  if (vertices != live_vertices_) return "live vertex count is off";
  if (visited != 3 * faces) return "a vertex has several fans (non-manifold)";
  return {};
}

}  // namespace tempomesh
