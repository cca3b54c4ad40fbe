#include "tempomesh/remesh/detail/halfedge.h"
#include "support/shapes.h"
#include "tempomesh/core/topology.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <type_traits>

namespace tempomesh {
namespace {

using Vertex = HalfedgeMesh::Vertex;
using Face = HalfedgeMesh::Face;
using Halfedge = HalfedgeMesh::Halfedge;

TEST(HalfedgeMesh, BuildsAClosedMeshWithEveryHalfEdgePaired) {
  const Mesh s = test::icosphere(2);
  const HalfedgeMesh m(s.positions, s.faces);
  EXPECT_EQ(m.check(), "");
  EXPECT_EQ(m.vertex_count(), s.positions.size());
  EXPECT_EQ(m.face_count(), s.faces.size());
  for (const Halfedge h : m.halfedges()) EXPECT_TRUE(m.opp(h).valid());
  for (const Vertex v : m.vertices()) {
    EXPECT_FALSE(m.is_boundary_vertex(v));
    int n = 0;
    m.for_each_neighbor(v, [&](Vertex) { ++n; });
    EXPECT_EQ(n, m.valence(v));
  }
  const HalfedgeMesh::Repairs& r = m.repairs();
  EXPECT_EQ(r.faces_dropped + r.non_manifold_edges + r.vertices_split, 0u);
}

TEST(HalfedgeMesh, BoundaryFansAreWalkedFromEnd) {
  const Mesh g = test::grid(4);  // 5 x 5 vertices
  const HalfedgeMesh m(g.positions, g.faces);
  EXPECT_EQ(m.check(), "");
  std::size_t boundary = 0;
  for (const Vertex v : m.vertices()) {
    boundary += m.is_boundary_vertex(v);
    // Neighbours counted through the fan equal the distinct edges at v.
    int n = 0;
    m.for_each_neighbor(v, [&](Vertex) { ++n; });
    EXPECT_EQ(n, m.valence(v)) << v.idx();
  }
  EXPECT_EQ(boundary, 16u);
}

TEST(HalfedgeMesh, RepairsPolygonSoup) {
  Mesh s = test::icosphere(1);
  const auto base = static_cast<std::uint32_t>(s.positions.size());
  // A face with a repeated index, a fin on an existing edge (three faces on it),
  // and a second sphere touching the first at one shared vertex (two fans).
  s.faces.push_back({s.faces[0][0], s.faces[0][0], s.faces[0][1]});
  s.positions.emplace_back(0, 0, 3);
  s.faces.push_back({s.faces[0][0], s.faces[0][1], base});
  const Mesh t = test::icosphere(1);
  const auto off = static_cast<std::uint32_t>(s.positions.size());
  for (const Vec3& p : t.positions) s.positions.push_back(p + Vec3(2, 0, 0));
  for (Tri f : t.faces) {
    for (auto& i : f) i = i == 0 ? 0u : i + off;  // vertex 0 of both spheres is shared
    s.faces.push_back(f);
  }
  const HalfedgeMesh m(s.positions, s.faces);
  EXPECT_EQ(m.check(), "");
  EXPECT_EQ(m.repairs().faces_dropped, 1u);
  EXPECT_EQ(m.repairs().non_manifold_edges, 1u);
  EXPECT_GE(m.repairs().vertices_split, 1u);
  EXPECT_EQ(analyze_topology(m.to_mesh()).non_manifold_vertices, 0u);
}

TEST(HalfedgeMesh, SplitKeepsInvariantsAndConstraints) {
  const Mesh s = test::icosphere(1);
  HalfedgeMesh m(s.positions, s.faces);
  const Halfedge h(0);
  const Vertex a = m.from(h), b = m.to(h);
  m.set_feature(h, true);
  const Vertex v = m.split(h, 0.5 * (m.point(a) + m.point(b)));
  EXPECT_EQ(m.check(), "");
  EXPECT_EQ(m.face_count(), s.faces.size() + 2);
  EXPECT_EQ(m.valence(v), 4);
  EXPECT_TRUE(m.is_feature(m.find_halfedge(a, v)));
  EXPECT_TRUE(m.is_feature(m.find_halfedge(v, b)));
  EXPECT_FALSE(m.find_halfedge(a, b).valid());
  int features = 0;
  m.for_each_outgoing(v, [&](Halfedge g) { features += m.is_feature(g); });
  EXPECT_EQ(features, 2);  // v -> b and v -> a (the partner of a -> v)
  // On a boundary edge: one new face.
  const Mesh g = test::grid(2);
  HalfedgeMesh mg(g.positions, g.faces);
  Halfedge boundary;
  for (const Halfedge k : mg.halfedges()) {
    if (!boundary.valid() && mg.is_boundary_halfedge(k)) boundary = k;
  }
  ASSERT_TRUE(boundary.valid());
  const Vertex w = mg.split(boundary, 0.5 * (mg.point(mg.from(boundary)) + mg.point(mg.to(boundary))));
  EXPECT_EQ(mg.check(), "");
  EXPECT_TRUE(mg.is_boundary_vertex(w));
  EXPECT_EQ(mg.face_count(), g.faces.size() + 1);
}

TEST(HalfedgeMesh, CollapseRefusesWhatWouldBreakTheManifold) {
  // A tetrahedron: every collapse would leave two faces glued back to back.
  Mesh t;
  t.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  t.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  HalfedgeMesh m(t.positions, t.faces);
  ASSERT_EQ(m.check(), "");
  for (const Halfedge h : m.halfedges()) EXPECT_FALSE(m.collapse_is_topologically_ok(h));
  // A lone triangle is all ear.
  Mesh one;
  one.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  one.faces = {{0, 1, 2}};
  HalfedgeMesh m1(one.positions, one.faces);
  for (const Halfedge h : m1.halfedges()) EXPECT_FALSE(m1.collapse_is_topologically_ok(h));
}

TEST(HalfedgeMesh, RandomOperationsKeepAValidManifold) {
  for (const Mesh& s : {test::icosphere(3), test::grid(12)}) {
    HalfedgeMesh m(s.positions, s.faces);
    const auto euler = [&] {
      const TopologyReport t = analyze_topology(m.to_mesh());
      return t.euler_characteristic;
    };
    const long chi = euler();
    std::mt19937 rng(7);
    int splits = 0, collapses = 0, flips = 0;
    for (int step = 0; step < 3000; ++step) {
      const Halfedge h(static_cast<std::uint32_t>(rng() % m.halfedge_slots()));
      if (!m.face_alive(HalfedgeMesh::face(h))) continue;
      switch (rng() % 3) {
        case 0:
          m.split(h, 0.5 * (m.point(m.from(h)) + m.point(m.to(h))));
          ++splits;
          break;
        case 1:
          if (m.collapse_is_topologically_ok(h)) {
            const Vertex v1 = m.to(h);
            m.collapse(h);
            EXPECT_TRUE(m.vertex_alive(v1));
            ++collapses;
          }
          break;
        default:
          if (m.flip_is_topologically_ok(h)) {
            m.flip(h);
            ++flips;
          }
      }
      if (step % 500 == 0) {
        ASSERT_EQ(m.check(), "") << "step " << step;
        m.compact();
        ASSERT_EQ(m.check(), "") << "after compaction, step " << step;
      }
    }
    EXPECT_EQ(m.check(), "");
    EXPECT_GT(splits, 500);
    EXPECT_GT(collapses, 200);
    EXPECT_GT(flips, 200);
    // Operations change neither genus nor boundary count: the Euler characteristic stays.
    EXPECT_EQ(euler(), chi);
    const TopologyReport t = analyze_topology(m.to_mesh());
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.components, 1u);
  }
}

TEST(HalfedgeMesh, FlipTurnsTheDiagonalOfAQuad) {
  Mesh q;
  q.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  q.faces = {{0, 1, 2}, {0, 2, 3}};
  HalfedgeMesh m(q.positions, q.faces);
  const Halfedge h = m.find_halfedge(Vertex(0), Vertex(2));
  ASSERT_TRUE(h.valid());
  ASSERT_TRUE(m.flip_is_topologically_ok(h));
  m.flip(h);
  EXPECT_EQ(m.check(), "");
  EXPECT_FALSE(m.find_halfedge(Vertex(0), Vertex(2)).valid());
  EXPECT_TRUE(m.find_halfedge(Vertex(1), Vertex(3)).valid() || m.find_halfedge(Vertex(3), Vertex(1)).valid());
  EXPECT_FALSE(m.flip_is_topologically_ok(m.find_halfedge(Vertex(0), Vertex(1))));  // a boundary edge
  // In a closed icosahedron: the new edge exists in both directions.
  const Mesh o = test::icosphere(0);
  HalfedgeMesh mo(o.positions, o.faces);
  const Halfedge g(0);
  const Vertex a = mo.from(g), b = mo.to(g);
  const Vertex c = mo.from(HalfedgeMesh::prev(g)), d = mo.from(HalfedgeMesh::prev(mo.opp(g)));
  ASSERT_TRUE(mo.flip_is_topologically_ok(g));
  mo.flip(g);
  EXPECT_EQ(mo.check(), "");
  EXPECT_FALSE(mo.find_halfedge(a, b).valid());
  EXPECT_TRUE(mo.find_halfedge(c, d).valid());
  EXPECT_TRUE(mo.find_halfedge(d, c).valid());
}

template <class Container, class I>
concept IndexableBy = requires(Container& c, I i) {
  c[i];
};

TEST(Index, TypedIndicesDoNotMix) {
  // A vertex, a face and a half-edge index are different types: none converts
  // to another or to an integer, and an IndexedVector takes only its own kind.
  static_assert(!std::is_convertible_v<Vertex, Face>);
  static_assert(!std::is_convertible_v<Halfedge, Vertex>);
  static_assert(!std::is_convertible_v<std::uint32_t, Vertex>);
  static_assert(!std::is_convertible_v<Vertex, std::uint32_t>);
  static_assert(!std::is_invocable_v<decltype(&HalfedgeMesh::point), const HalfedgeMesh&, Halfedge>);
  static_assert(std::is_invocable_v<decltype(&HalfedgeMesh::point), const HalfedgeMesh&, Vertex>);
  static_assert(sizeof(Vertex) == sizeof(std::uint32_t));
  IndexedVector<Face, int> per_face(3, 7);
  static_assert(IndexableBy<IndexedVector<Face, int>, Face>);
  static_assert(!IndexableBy<IndexedVector<Face, int>, Vertex>);
  static_assert(!IndexableBy<IndexedVector<Face, int>, std::uint32_t>);
  EXPECT_EQ(per_face[Face(2)], 7);
  EXPECT_FALSE(Vertex().valid());
  EXPECT_TRUE(Vertex(0).valid());
  EXPECT_LT(Halfedge(3), Halfedge(4));
  EXPECT_EQ(HalfedgeMesh::face(Halfedge(7)), Face(2));
  EXPECT_EQ(HalfedgeMesh::halfedge(Face(2), 1), Halfedge(7));
  EXPECT_EQ(HalfedgeMesh::corner(Halfedge(7)), 1u);
  EXPECT_EQ(HalfedgeMesh::next(Halfedge(8)), Halfedge(6));
  EXPECT_EQ(HalfedgeMesh::prev(Halfedge(6)), Halfedge(8));
  std::uint32_t seen = 0;
  for (const Face f : IndexRange<Face>(3)) seen += f.idx();
  EXPECT_EQ(seen, 3u);
}

}  // namespace
}  // namespace tempomesh
