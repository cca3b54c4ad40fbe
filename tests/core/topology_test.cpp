#include "tempomesh/core/topology.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tempomesh {
namespace {

Mesh translated(Mesh m, const Vec3& d) {
  for (Vec3& p : m.positions) p += d;
  return m;
}

Mesh merged(const Mesh& a, const Mesh& b) {
  Mesh m = a;
  const auto off = static_cast<std::uint32_t>(a.positions.size());
  m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
  for (Tri t : b.faces) m.faces.push_back({t[0] + off, t[1] + off, t[2] + off});
  return m;
}

TEST(Topology, ClosedSphere) {
  const Mesh m = test::icosphere(2);
  const TopologyReport r = analyze_topology(m);
  EXPECT_EQ(r.vertices, 162u);
  EXPECT_EQ(r.faces, 320u);
  EXPECT_EQ(r.edges, 480u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.non_manifold_vertices, 0u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.euler_characteristic, 2);
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.manifold());
}

TEST(Topology, VertexFacesListEachFaceAtItsCornersInFaceOrder) {
  Mesh m;
  m.positions.assign(5, Vec3::Zero());
  m.faces = {{0, 1, 2}, {0, 2, 3}, {0, 3, 9}, {3, 2, 4}};  // the third has a corner out of range
  const VertexFaces vf = vertex_faces(m);
  ASSERT_EQ(vf.first.size(), 6u);
  auto faces_of = [&](std::uint32_t v) {
    return std::vector<std::uint32_t>(vf.face.begin() + vf.first[v], vf.face.begin() + vf.first[v + 1]);
  };
  EXPECT_EQ(faces_of(0), (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(faces_of(2), (std::vector<std::uint32_t>{0, 1, 3}));
  EXPECT_EQ(faces_of(3), (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(faces_of(4), (std::vector<std::uint32_t>{3}));
  EXPECT_EQ(vf.face.size(), 9u);
}

TEST(Topology, OpenGridHasBoundary) {
  const TopologyReport r = analyze_topology(test::grid(4));
  EXPECT_EQ(r.boundary_edges, 16u);
  EXPECT_EQ(r.euler_characteristic, 1);
  EXPECT_EQ(r.uv_charts, 1u);
  EXPECT_EQ(r.uv_seam_edges, 0u);
  EXPECT_FALSE(r.closed());
  EXPECT_TRUE(r.manifold());
}

TEST(Topology, ComponentsAndIsolatedVertices) {
  Mesh m = merged(test::cube(), translated(test::icosphere(1), Vec3(5, 0, 0)));
  m.positions.emplace_back(9, 9, 9);  // used by no face
  const TopologyReport r = analyze_topology(m);
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.isolated_vertices, 1u);
  std::size_t count = 0;
  const auto labels = face_components(m, &count);
  EXPECT_EQ(count, 2u);
  EXPECT_EQ(labels.front(), 0u);
  EXPECT_EQ(labels.back(), 1u);
}

TEST(Topology, NonManifoldEdge) {
  // Three triangles sharing the edge (0, 1).
  Mesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 1, 0), Vec3(0.5, -1, 0), Vec3(0.5, 0, 1)};
  m.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const TopologyReport r = analyze_topology(m);
  EXPECT_EQ(r.non_manifold_edges, 1u);
  EXPECT_FALSE(r.manifold());
}

TEST(Topology, NonManifoldVertexBowtie) {
  // Two triangles touching at vertex 0 only.
  Mesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(-1, 0, 0), Vec3(-1, -1, 0)};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  const TopologyReport r = analyze_topology(m);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.components, 1u);
}

TEST(Topology, TwoCubesSharingACorner) {
  const Mesh m = merged(test::cube(), translated(test::cube(), Vec3(1, 1, 1)));
  Mesh glued = m;
  // Weld vertex 7 of the first cube (1,1,1) with vertex 0 of the second.
  for (Tri& t : glued.faces)
    for (auto& v : t)
      if (v == 8) v = 7;
  const TopologyReport r = analyze_topology(glued);
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.isolated_vertices, 1u);
  EXPECT_EQ(r.components, 1u);
}

TEST(Topology, UvSeamsKeepTheSurfaceConnected) {
  const Mesh m = test::cube(1.0, true);
  const TopologyReport r = analyze_topology(m);
  EXPECT_EQ(r.components, 1u);
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.uv_charts, 6u);
  EXPECT_EQ(r.uv_seam_edges, 12u);  // every cube edge; face diagonals are inside charts
}

TEST(Topology, UniqueEdgesCountFaces) {
  const auto edges = unique_edges(test::grid(1));
  ASSERT_EQ(edges.size(), 5u);
  std::size_t interior = 0;
  for (const Edge& e : edges) {
    EXPECT_LT(e.v0, e.v1);
    interior += e.face_count == 2;
  }
  EXPECT_EQ(interior, 1u);
}

TEST(Topology, DegenerateFacesAreCounted) {
  Mesh m = test::cube();
  m.positions.emplace_back(0.5, 0, 0);
  m.faces.push_back({0, 8, 1});  // collinear, zero area (also makes a non-manifold edge)
  EXPECT_EQ(analyze_topology(m).degenerate_faces, 1u);
}

TEST(Topology, VertexAdjacencyListsEveryEdgeBothWaysWithItsLength) {
  const Mesh m = test::icosphere(2, 1.0);
  const VertexAdjacency g = vertex_adjacency(m);
  ASSERT_EQ(g.first.size(), m.positions.size() + 1);
  EXPECT_EQ(g.next.size(), 2 * unique_edges(m).size());
  for (std::uint32_t v = 0; v < m.positions.size(); ++v) {
    EXPECT_GE(g.first[v + 1] - g.first[v], 5u);  // an icosphere's valences are 5 and 6
    for (std::uint32_t e = g.first[v]; e < g.first[v + 1]; ++e) {
      const std::uint32_t w = g.next[e];
      EXPECT_NEAR(g.length[e], (m.positions[v] - m.positions[w]).norm(), 1e-12);
      bool back = false;
      for (std::uint32_t f = g.first[w]; f < g.first[w + 1]; ++f) back = back || g.next[f] == v;
      EXPECT_TRUE(back);
    }
  }
}

/// `mesh` without the faces that have a corner within `r` of `centre` (a hole).
Mesh holed(const Mesh& mesh, const Vec3& centre, double r) {
  Mesh m = mesh;
  m.faces.clear();
  for (const Tri& t : mesh.faces) {
    bool near = false;
    for (std::uint32_t v : t) near = near || (mesh.positions[v] - centre).norm() < r;
    if (!near) m.faces.push_back(t);
  }
  return m;
}

TEST(Topology, SignatureIgnoresTheTriangulation) {
  // Two triangulations of one sphere, and of one torus: equal signatures.
  EXPECT_EQ(topology_signature(test::icosphere(2)), topology_signature(test::icosphere(4)));
  EXPECT_EQ(topology_signature(test::torus(24)), topology_signature(test::torus(40)));
  const TopologySignature sphere = topology_signature(test::icosphere(3));
  ASSERT_EQ(sphere.parts.size(), 1u);
  EXPECT_EQ(sphere.parts[0].euler, 2);
  EXPECT_EQ(sphere.parts[0].loops, 0u);
  const TopologySignature ring = topology_signature(test::torus(32));
  ASSERT_EQ(ring.parts.size(), 1u);
  EXPECT_EQ(ring.parts[0].euler, 0);  // genus 1
}

TEST(Topology, SignatureSeesHandlesPartsAndHolesThatMatter) {
  const TopologySignature sphere = topology_signature(test::icosphere(4));
  EXPECT_NE(topology_signature(test::torus(32)), sphere);  // a handle
  // A second part as large: two parts; debris below 1 % of the area: left out.
  EXPECT_EQ(
      topology_signature(merged(test::icosphere(4), translated(test::icosphere(4), {5, 0, 0}))).parts.size(),
      2u);
  Mesh debris = test::icosphere(4);
  for (Vec3& p : debris.positions) p *= 0.05;
  EXPECT_EQ(topology_signature(merged(test::icosphere(4), translated(debris, {5, 0, 0}))), sphere);
  // A hole the size of a fifth of the radius: a loop; one missing triangle: none.
  const Mesh sphere4 = test::icosphere(4);
  const TopologySignature hole = topology_signature(holed(sphere4, {1, 0, 0}, 0.2));
  ASSERT_EQ(hole.parts.size(), 1u);
  EXPECT_EQ(hole.parts[0].loops, 1u);
  EXPECT_EQ(hole.parts[0].euler, 1);
  Mesh one = sphere4;
  one.faces.erase(one.faces.begin());
  EXPECT_EQ(topology_signature(one), sphere);
}

TEST(Topology, SmallHandlesAreClosedNecksAreNot) {
  // A ring whose tube is thin (a loop of 0.19 round it, the diagonal 2.9): a handle a
  // reconstruction's bridge makes; a thick ring's (1.9 round, diagonal 3.7) is a handle that matters.
  const Mesh thin = test::torus(64, 0.03), thick = test::torus(32);
  EXPECT_EQ(small_handles(thin, 0.3), std::vector<long>{1});
  EXPECT_EQ(small_handles(thick, 0.3), std::vector<long>{0});
  const TopologySignature sphere = topology_signature(test::icosphere(3));
  EXPECT_EQ(topology_signature(thin), sphere);
  EXPECT_NE(topology_signature(test::torus(32)), sphere);
  TopologySignatureOptions every;
  every.min_handle_loop = 0;  // every handle counts
  EXPECT_NE(topology_signature(thin, every), sphere);
  // Two balls joined by a thin neck: balls round the neck are rings, but cutting one out
  // splits the surface: no handle.
  Mesh dumbbell = test::icosphere(5);
  for (Vec3& p : dumbbell.positions) {
    const double squeeze = 1 - 0.9 * std::exp(-(p.z() / 0.25) * (p.z() / 0.25));
    p.x() *= squeeze;
    p.y() *= squeeze;
  }
  EXPECT_EQ(small_handles(dumbbell, 0.4), std::vector<long>{0});
  EXPECT_EQ(topology_signature(dumbbell), sphere);
  // The thin ring cut across (a bent tube with two ends): no handle.
  Mesh cut = thin;
  cut.faces.resize(cut.faces.size() - 128u);  // the last ring of quads
  EXPECT_EQ(small_handles(cut, 0.3), std::vector<long>{0});
}

TEST(Topology, LargestMarkedPatch) {
  const Mesh g = test::grid(10);  // 11 x 11 vertices on the unit square
  std::vector<bool> marked(g.positions.size(), false);
  EXPECT_EQ(largest_marked_patch(g, marked).vertices, 0u);
  // A 3 x 3 block of vertices and a lone vertex far from it.
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) marked[i * 11 + j] = true;
  marked[8 * 11 + 8] = true;
  const VertexPatch p = largest_marked_patch(g, marked);
  EXPECT_EQ(p.vertices, 9u);
  // A vertex's area is a third of its faces' (cells of 0.01): between 1/3 and 1 cell each.
  EXPECT_GT(p.area, 9 * 0.01 / 3);
  EXPECT_LT(p.area, 9 * 0.01);
}

}  // namespace
}  // namespace tempomesh
