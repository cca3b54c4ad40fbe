// A compact half-edge structure for triangle meshes, made for local
// operations (edge split, collapse, flip) at the speed remeshing needs.
//
// Corner-table layout: face f owns half-edges 3f, 3f+1, 3f+2, so next and
// previous are arithmetic and only each half-edge's origin vertex and its
// opposite are stored. A half-edge with no opposite lies on a boundary. Dead
// faces and vertices are marked and removed by `compact()`.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace tempomesh {

class HalfedgeMesh {
 public:
  static constexpr std::uint32_t kNone = UINT32_MAX;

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
  [[nodiscard]] static std::uint32_t next(std::uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
  [[nodiscard]] static std::uint32_t prev(std::uint32_t h) { return h % 3 == 0 ? h + 2 : h - 1; }
  [[nodiscard]] static std::uint32_t face(std::uint32_t h) { return h / 3; }
  [[nodiscard]] std::uint32_t from(std::uint32_t h) const { return vert_[h]; }
  [[nodiscard]] std::uint32_t to(std::uint32_t h) const { return vert_[next(h)]; }
  [[nodiscard]] std::uint32_t opp(std::uint32_t h) const { return opp_[h]; }
  /// An outgoing half-edge of a live vertex.
  [[nodiscard]] std::uint32_t out(std::uint32_t v) const { return out_[v]; }

  [[nodiscard]] std::size_t vertex_slots() const { return pos_.size(); }
  [[nodiscard]] std::size_t face_slots() const { return vert_.size() / 3; }
  [[nodiscard]] std::size_t halfedge_slots() const { return vert_.size(); }
  [[nodiscard]] bool face_alive(std::uint32_t f) const { return vert_[3 * std::size_t{f}] != kNone; }
  [[nodiscard]] bool vertex_alive(std::uint32_t v) const { return out_[v] != kNone; }
  [[nodiscard]] std::size_t vertex_count() const { return live_vertices_; }
  [[nodiscard]] std::size_t face_count() const { return live_faces_; }

  [[nodiscard]] const Vec3& point(std::uint32_t v) const { return pos_[v]; }
  void set_point(std::uint32_t v, const Vec3& p) { pos_[v] = p; }
  [[nodiscard]] const std::vector<Vec3>& points() const { return pos_; }

  /// True for one half-edge of each edge (the one with the smaller index, or a boundary one).
  [[nodiscard]] bool is_edge_representative(std::uint32_t h) const { return opp_[h] == kNone || h < opp_[h]; }
  [[nodiscard]] bool is_boundary_halfedge(std::uint32_t h) const { return opp_[h] == kNone; }
  [[nodiscard]] bool is_boundary_vertex(std::uint32_t v) const { return (vflag_[v] & kBoundaryVertex) != 0; }
  [[nodiscard]] double length(std::uint32_t h) const { return (pos_[to(h)] - pos_[from(h)]).norm(); }
  [[nodiscard]] double squared_length(std::uint32_t h) const {
    return (pos_[to(h)] - pos_[from(h)]).squaredNorm();
  }

  /// Calls fn(h) for every half-edge leaving v (one per incident face).
  template <typename Fn>
  void for_each_outgoing(std::uint32_t v, Fn&& fn) const {
    const std::uint32_t start = out_[v];
    std::uint32_t h = start;
    do {
      fn(h);
      h = opp_[prev(h)];  // counter-clockwise
    } while (h != kNone && h != start);
    if (h == start) return;
    // A boundary vertex: go clockwise from the start to the other end of the fan.
    h = start;
    while (opp_[h] != kNone) {
      h = next(opp_[h]);
      fn(h);
    }
  }

  /// Calls fn(w) for every neighbour w of v.
  template <typename Fn>
  void for_each_neighbor(std::uint32_t v, Fn&& fn) const {
    for_each_outgoing(v, [&](std::uint32_t h) {
      fn(to(h));
      const std::uint32_t p = prev(h);
      if (opp_[p] == kNone) fn(from(p));  // the far end of a boundary fan
    });
  }

  [[nodiscard]] int valence(std::uint32_t v) const;

  // --- per-edge constraint flags (kept on both half-edges) ---------------
  [[nodiscard]] bool is_feature(std::uint32_t h) const { return hflag_[h] != 0; }
  void set_feature(std::uint32_t h, bool on);
  /// A boundary or feature edge: it may only be split or collapsed along itself.
  [[nodiscard]] bool is_constrained(std::uint32_t h) const { return opp_[h] == kNone || hflag_[h] != 0; }

  // --- per-vertex flags ----------------------------------------------------
  /// A vertex on a constrained line (boundary, feature or seam).
  [[nodiscard]] bool on_line(std::uint32_t v) const {
    return (vflag_[v] & (kBoundaryVertex | kLineVertex)) != 0;
  }
  [[nodiscard]] bool locked(std::uint32_t v) const { return (vflag_[v] & kLockedVertex) != 0; }
  /// A vertex that smoothing must not move (it may still be collapsed).
  [[nodiscard]] bool pinned(std::uint32_t v) const {
    return (vflag_[v] & (kLockedVertex | kPinnedVertex)) != 0;
  }
  void set_on_line(std::uint32_t v) { vflag_[v] |= kLineVertex; }
  void set_locked(std::uint32_t v) { vflag_[v] |= kLockedVertex; }
  void set_pinned(std::uint32_t v) { vflag_[v] |= kPinnedVertex; }

  /// A per-vertex value that follows the vertex through compaction; a split
  /// vertex starts with its edge's first end's. kNone at first.
  [[nodiscard]] std::uint32_t tag(std::uint32_t v) const { return tag_[v]; }
  void set_tag(std::uint32_t v, std::uint32_t t) { tag_[v] = t; }

  /// The half-edge from a to b, or kNone.
  [[nodiscard]] std::uint32_t find_halfedge(std::uint32_t a, std::uint32_t b) const;

  // --- local operations ----------------------------------------------------
  /// Makes room for that many more vertices and faces (splits add one vertex
  /// and up to two faces), so that a known number of splits reallocates once.
  void reserve(std::size_t extra_vertices, std::size_t extra_faces);

  /// Splits the edge of h at p; returns the new vertex. The two halves keep
  /// the edge's constraint; the new edges across the faces are free.
  std::uint32_t split(std::uint32_t h, const Vec3& p);

  /// Whether collapsing from(h) into to(h) keeps the mesh a manifold (link
  /// condition, no ears or tetrahedra left behind). Uses scratch marks.
  [[nodiscard]] bool collapse_is_topologically_ok(std::uint32_t h);

  /// Removes from(h), moving its faces to to(h); the faces of h's edge die.
  /// Where a dying face had a constrained edge, the edge it is merged into
  /// inherits the constraint. Call only when `collapse_is_topologically_ok`.
  void collapse(std::uint32_t h);

  /// Whether flipping the edge of h keeps the mesh valid (interior, the new
  /// edge does not exist yet, no vertex drops below valence 3).
  [[nodiscard]] bool flip_is_topologically_ok(std::uint32_t h) const;
  /// Replaces edge (a, b) of faces (a, b, c) and (b, a, d) by edge (c, d):
  /// h's face becomes (d, c, a) with h running from d to c, its opposite's
  /// face (c, d, b).
  void flip(std::uint32_t h);

  /// Drops dead faces and vertices; vertex and face indices change (order kept).
  void compact();

  /// Copies the live faces into a Mesh (positions compacted in order).
  [[nodiscard]] Mesh to_mesh() const;
  /// For each face slot: the input face it came from (split faces keep their parent's).
  [[nodiscard]] const std::vector<std::uint32_t>& face_origin() const { return origin_; }

  /// Checks every invariant (opposites symmetric and reversed, out-edges live
  /// and leaving their vertex, fans manifold); returns an empty string or what is wrong.
  [[nodiscard]] std::string check() const;

 private:
  enum : std::uint8_t { kBoundaryVertex = 1, kLineVertex = 2, kLockedVertex = 4, kPinnedVertex = 8 };
  void link(std::uint32_t a, std::uint32_t b) {
    if (a != kNone) opp_[a] = b;
    if (b != kNone) opp_[b] = a;
  }
  std::uint32_t add_face(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t origin);
  /// new_h takes over old_h's opposite and feature flag (old_h is left unlinked, unflagged).
  void hand_over(std::uint32_t old_h, std::uint32_t new_h);

  std::vector<Vec3> pos_;
  std::vector<std::uint32_t> out_;  // per vertex; kNone when dead
  std::vector<std::uint8_t> vflag_;
  std::vector<std::uint32_t> vert_;    // per half-edge: origin vertex; kNone in dead faces
  std::vector<std::uint32_t> opp_;     // per half-edge
  std::vector<std::uint8_t> hflag_;    // per half-edge: feature
  std::vector<std::uint32_t> origin_;  // per face
  std::vector<std::uint32_t> tag_;     // per vertex
  std::vector<std::uint32_t> mark_;    // per vertex scratch stamps
  std::uint32_t stamp_ = 0;
  std::size_t live_vertices_ = 0, live_faces_ = 0;
  Repairs repairs_;
};

}  // namespace tempomesh
