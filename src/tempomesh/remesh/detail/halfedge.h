// A compact half-edge structure for triangle meshes, made for local
// operations (edge split, collapse, flip) at the speed remeshing needs.
// Private to the remesh stage (not installed).
//
// Corner-table layout: face f owns half-edges 3f, 3f+1, 3f+2, so next and
// previous are arithmetic and only each half-edge's origin vertex and its
// opposite are stored. A half-edge with no opposite lies on a boundary. Dead
// faces and vertices are marked and removed by `compact()`. Vertices, faces
// and half-edges are typed indices (core/index.h): one cannot stand for another.
#pragma once

#include "tempomesh/core/index.h"
#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace tempomesh {

class HalfedgeMesh {
 public:
  using Vertex = Index<struct HalfedgeMeshVertexTag>;
  using Face = Index<struct HalfedgeMeshFaceTag>;
  using Halfedge = Index<struct HalfedgeMeshHalfedgeTag>;

  /// What building from a polygon soup had to repair.
  struct Repairs {
    std::size_t faces_dropped = 0;  ///< Faces with a repeated vertex index (no area, no orientation).
    std::size_t non_manifold_edges =
        0;  ///< Edges with more than two faces or two faces of the same orientation: left open (boundary).
    std::size_t vertices_split = 0;  ///< Extra copies made for vertices whose faces form several fans.
  };

  /// Builds the structure. Every face becomes a triangle here; input vertex i
  /// is vertex i (copies made for non-manifold vertices follow the input's);
  /// `face_origin()` maps faces back to input faces.
  HalfedgeMesh(const std::vector<Vec3>& positions, const std::vector<Tri>& faces);

  [[nodiscard]] const Repairs& repairs() const { return repairs_; }

  // --- navigation --------------------------------------------------------
  [[nodiscard]] static Halfedge next(Halfedge h) {
    const std::uint32_t i = h.idx();
    return Halfedge(i % 3 == 2 ? i - 2 : i + 1);
  }
  [[nodiscard]] static Halfedge prev(Halfedge h) {
    const std::uint32_t i = h.idx();
    return Halfedge(i % 3 == 0 ? i + 2 : i - 1);
  }
  [[nodiscard]] static Face face(Halfedge h) { return Face(h.idx() / 3); }
  /// The half-edge of face f leaving its corner k (0, 1, 2).
  [[nodiscard]] static Halfedge halfedge(Face f, std::uint32_t k = 0) { return Halfedge(3 * f.idx() + k); }
  /// Which corner of its face h leaves (0, 1, 2).
  [[nodiscard]] static std::uint32_t corner(Halfedge h) { return h.idx() % 3; }
  [[nodiscard]] Vertex from(Halfedge h) const { return vert_[h]; }
  [[nodiscard]] Vertex to(Halfedge h) const { return vert_[next(h)]; }
  /// The opposite half-edge; invalid on a boundary.
  [[nodiscard]] Halfedge opp(Halfedge h) const { return opp_[h]; }
  /// An outgoing half-edge of a live vertex.
  [[nodiscard]] Halfedge out(Vertex v) const { return out_[v]; }

  [[nodiscard]] std::size_t vertex_slots() const { return pos_.size(); }
  [[nodiscard]] std::size_t face_slots() const { return vert_.size() / 3; }
  [[nodiscard]] std::size_t halfedge_slots() const { return vert_.size(); }
  /// Every slot, dead ones included (test with `vertex_alive` and `face_alive`).
  [[nodiscard]] IndexRange<Vertex> vertices() const { return IndexRange<Vertex>(vertex_slots()); }
  [[nodiscard]] IndexRange<Face> faces() const { return IndexRange<Face>(face_slots()); }
  [[nodiscard]] IndexRange<Halfedge> halfedges() const { return IndexRange<Halfedge>(halfedge_slots()); }
  [[nodiscard]] bool face_alive(Face f) const { return vert_[halfedge(f)].valid(); }
  [[nodiscard]] bool vertex_alive(Vertex v) const { return out_[v].valid(); }
  [[nodiscard]] std::size_t vertex_count() const { return live_vertices_; }
  [[nodiscard]] std::size_t face_count() const { return live_faces_; }

  [[nodiscard]] const Vec3& point(Vertex v) const { return pos_[v]; }
  void set_point(Vertex v, const Vec3& p) { pos_[v] = p; }
  /// The positions of every vertex slot, in slot order.
  [[nodiscard]] const std::vector<Vec3>& points() const { return pos_.vector(); }

  /// True for one half-edge of each edge (the one with the smaller index, or a boundary one).
  [[nodiscard]] bool is_edge_representative(Halfedge h) const { return !opp_[h].valid() || h < opp_[h]; }
  [[nodiscard]] bool is_boundary_halfedge(Halfedge h) const { return !opp_[h].valid(); }
  [[nodiscard]] bool is_boundary_vertex(Vertex v) const { return (vflag_[v] & kBoundaryVertex) != 0; }
  [[nodiscard]] double length(Halfedge h) const { return (pos_[to(h)] - pos_[from(h)]).norm(); }
  [[nodiscard]] double squared_length(Halfedge h) const {
    return (pos_[to(h)] - pos_[from(h)]).squaredNorm();
  }

  /// Calls fn(h) for every half-edge leaving v (one per incident face).
  template <typename Fn>
  void for_each_outgoing(Vertex v, Fn&& fn) const {
    const Halfedge start = out_[v];
    Halfedge h = start;
    do {
      fn(h);
      h = opp_[prev(h)];  // counter-clockwise
    } while (h.valid() && h != start);
    if (h == start) return;
    // A boundary vertex: go clockwise from the start to the other end of the fan.
    h = start;
    while (opp_[h].valid()) {
      h = next(opp_[h]);
      fn(h);
    }
  }

  /// Calls fn(w) for every neighbour w of v.
  template <typename Fn>
  void for_each_neighbor(Vertex v, Fn&& fn) const {
    for_each_outgoing(v, [&](Halfedge h) {
      fn(to(h));
      const Halfedge p = prev(h);
      if (!opp_[p].valid()) fn(from(p));  // the far end of a boundary fan
    });
  }

  [[nodiscard]] int valence(Vertex v) const;

  // --- per-edge constraint flags (kept on both half-edges) ---------------
  [[nodiscard]] bool is_feature(Halfedge h) const { return hflag_[h] != 0; }
  void set_feature(Halfedge h, bool on);
  /// A boundary or feature edge: it may only be split or collapsed along itself.
  [[nodiscard]] bool is_constrained(Halfedge h) const { return !opp_[h].valid() || hflag_[h] != 0; }

  // --- per-vertex flags ----------------------------------------------------
  /// A vertex on a constrained line (boundary, feature or seam).
  [[nodiscard]] bool on_line(Vertex v) const { return (vflag_[v] & (kBoundaryVertex | kLineVertex)) != 0; }
  [[nodiscard]] bool locked(Vertex v) const { return (vflag_[v] & kLockedVertex) != 0; }
  /// A vertex that smoothing must not move (it may still be collapsed).
  [[nodiscard]] bool pinned(Vertex v) const { return (vflag_[v] & (kLockedVertex | kPinnedVertex)) != 0; }
  void set_on_line(Vertex v) { vflag_[v] |= kLineVertex; }
  void set_locked(Vertex v) { vflag_[v] |= kLockedVertex; }
  void set_pinned(Vertex v) { vflag_[v] |= kPinnedVertex; }

  /// A per-vertex value that follows the vertex through compaction; a split
  /// vertex starts with its edge's first end's. kNoTag at first.
  static constexpr std::uint32_t kNoTag = UINT32_MAX;
  [[nodiscard]] std::uint32_t tag(Vertex v) const { return tag_[v]; }
  void set_tag(Vertex v, std::uint32_t t) { tag_[v] = t; }

  /// The half-edge from a to b, or an invalid one.
  [[nodiscard]] Halfedge find_halfedge(Vertex a, Vertex b) const;

  // --- local operations ----------------------------------------------------
  /// Makes room for that many more vertices and faces (splits add one vertex
  /// and up to two faces), so that a known number of splits reallocates once.
  void reserve(std::size_t extra_vertices, std::size_t extra_faces);

  /// Splits the edge of h at p; returns the new vertex. The two halves keep
  /// the edge's constraint; the new edges across the faces are free.
  Vertex split(Halfedge h, const Vec3& p);

  /// Whether collapsing from(h) into to(h) keeps the mesh a manifold (link
  /// condition, no ears or tetrahedra left behind). Uses scratch marks.
  [[nodiscard]] bool collapse_is_topologically_ok(Halfedge h);

  /// Removes from(h), moving its faces to to(h); the faces of h's edge die.
  /// Where a dying face had a constrained edge, the edge it is merged into
  /// inherits the constraint. Call only when `collapse_is_topologically_ok`.
  void collapse(Halfedge h);

  /// Whether flipping the edge of h keeps the mesh valid (interior, the new
  /// edge does not exist yet, no vertex drops below valence 3).
  [[nodiscard]] bool flip_is_topologically_ok(Halfedge h) const;
  /// Replaces edge (a, b) of faces (a, b, c) and (b, a, d) by edge (c, d):
  /// h's face becomes (d, c, a) with h running from d to c, its opposite's
  /// face (c, d, b).
  void flip(Halfedge h);

  /// Drops dead faces and vertices; vertex and face indices change (order kept).
  void compact();

  /// Copies the live faces into a Mesh (positions compacted in order).
  [[nodiscard]] Mesh to_mesh() const;
  /// For each face slot: the input face it came from (split faces keep their parent's).
  [[nodiscard]] const std::vector<std::uint32_t>& face_origin() const { return origin_.vector(); }

  /// Checks every invariant (opposites symmetric and reversed, out-edges live
  /// and leaving their vertex, fans manifold); returns an empty string or what is wrong.
  [[nodiscard]] std::string check() const;

 private:
  enum : std::uint8_t { kBoundaryVertex = 1, kLineVertex = 2, kLockedVertex = 4, kPinnedVertex = 8 };
  /// Makes a and b opposites (either may be invalid: the other becomes a boundary).
  void link(Halfedge a, Halfedge b) {
    if (a.valid()) opp_[a] = b;
    if (b.valid()) opp_[b] = a;
  }
  Face add_face(Vertex a, Vertex b, Vertex c, std::uint32_t origin);
  /// new_h takes over old_h's opposite and feature flag (old_h is left unlinked, unflagged).
  void hand_over(Halfedge old_h, Halfedge new_h);

  IndexedVector<Vertex, Vec3> pos_;
  IndexedVector<Vertex, Halfedge> out_;  // invalid when the vertex is dead
  IndexedVector<Vertex, std::uint8_t> vflag_;
  IndexedVector<Halfedge, Vertex> vert_;  // origin vertex; invalid in dead faces
  IndexedVector<Halfedge, Halfedge> opp_;
  IndexedVector<Halfedge, std::uint8_t> hflag_;  // feature
  IndexedVector<Face, std::uint32_t> origin_;    // the input face
  IndexedVector<Vertex, std::uint32_t> tag_;
  IndexedVector<Vertex, std::uint32_t> mark_;  // scratch stamps
  std::uint32_t stamp_ = 0;
  std::size_t live_vertices_ = 0, live_faces_ = 0;
  Repairs repairs_;
};

}  // namespace tempomesh
