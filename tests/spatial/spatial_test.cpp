#include "tempomesh/core/error.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/spatial/point_tree.h"
#include "tempomesh/spatial/sampling.h"
#include "tempomesh/spatial/walk.h"

#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace tempomesh {
namespace {

TEST(ClosestPointOnTriangle, Regions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_LT((closest_point_on_triangle(Vec3(0.2, 0.2, 1), a, b, c) - Vec3(0.6, 0.2, 0.2)).norm(),
            1e-12);                                                               // interior
  EXPECT_EQ(closest_point_on_triangle(Vec3(-1, -1, 0), a, b, c), Vec3(1, 0, 0));  // vertex a
  EXPECT_LT((closest_point_on_triangle(Vec3(0.5, -2, 0), a, b, c) - Vec3(0.5, 0.5, 0)).norm(),
            1e-12);  // edge ab
  EXPECT_LT((closest_point_on_triangle(Vec3(1, 1, 0), a, b, c) - Vec3(0, 0.5, 0.5)).norm(),
            1e-12);  // edge bc
  // Degenerate (collinear) triangle still gives a point of it.
  const Vec3 bary = closest_point_on_triangle(Vec3(5, 1, 0), a, b, Vec3(2, 0, 0));
  EXPECT_NEAR(bary.sum(), 1.0, 1e-12);
}

TEST(TriangleBvh, MatchesBruteForce) {
  Mesh m = test::icosphere(3, 2.0);
  for (Vec3& p : m.positions) p.x() *= 1.7;  // an ellipsoid, so distances vary
  const TriangleBvh bvh(m);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4, 4);
  for (int i = 0; i < 300; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const ClosestPoint c = bvh.closest(p);
    EXPECT_NEAR(c.distance, test::point_mesh_distance(p, m), 1e-12);
    EXPECT_NEAR((c.point - p).norm(), c.distance, 1e-12);
    const Tri& t = m.faces[c.face];
    const Vec3 q = c.barycentric[0] * m.positions[t[0]] + c.barycentric[1] * m.positions[t[1]] +
                   c.barycentric[2] * m.positions[t[2]];
    EXPECT_LT((q - c.point).norm(), 1e-12);
  }
}

TEST(TriangleBvh, ABoundedSearchFindsWhatTheSearchFindsBitForBit) {
  // A flat grid far from the origin, every face twice: queries above its vertices and edges
  // tie between many faces. Bounded by any face (the answer's twin, a neighbour, one far
  // away), the search must give the unbounded answer exactly, ties included; a hint, which is
  // tried first, keeps the twin instead.
  Mesh m;
  constexpr int kCells = 12;
  const Vec3 origin(1.0e4, -2.5e3, 7.0e3);
  for (int y = 0; y <= kCells; ++y)
    for (int x = 0; x <= kCells; ++x) m.positions.push_back(origin + Vec3(0.1 * x, 0.1 * y, 0.0));
  for (int y = 0; y < kCells; ++y)
    for (int x = 0; x < kCells; ++x) {
      const auto v = static_cast<std::uint32_t>(y * (kCells + 1) + x);
      m.faces.push_back({v, v + 1, v + kCells + 2});
      m.faces.push_back({v, v + kCells + 2, v + kCells + 1});
    }
  const auto once = static_cast<std::uint32_t>(m.faces.size());
  for (std::uint32_t f = 0; f < once; ++f) m.faces.push_back(m.faces[f]);
  const TriangleBvh bvh(m, false);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> cell(0, kCells);
  std::uniform_int_distribution<std::uint32_t> any_face(0, 2 * once - 1);
  std::uniform_real_distribution<double> height(-0.3, 0.3);
  int hint_took_the_twin = 0;
  for (int i = 0; i < 400; ++i) {
    // Above a vertex, or above the middle of an edge, or anywhere (a quarter of each kind).
    Vec3 p = origin + Vec3(0.1 * cell(rng), 0.1 * cell(rng), height(rng));
    if (i % 4 == 1) p.x() += 0.05;
    if (i % 4 == 2) p += Vec3(0.05, 0.05, 0.0);
    if (i % 4 == 3) p += Vec3(0.037 * height(rng), 0.021 * height(rng), 0.0);
    const ClosestPoint c = bvh.closest(p);
    EXPECT_NEAR(c.distance, test::point_mesh_distance(p, m), 1e-9) << i;
    const std::uint32_t twin = c.face < once ? c.face + once : c.face - once;
    for (const std::uint32_t near : {twin, c.face, any_face(rng), UINT32_MAX}) {
      const ClosestPoint b = bvh.closest_bounded(p, near);
      EXPECT_EQ(b.face, c.face) << i << " bounded by " << near;
      EXPECT_EQ(b.distance, c.distance) << i << " bounded by " << near;
      EXPECT_EQ(b.barycentric, c.barycentric) << i << " bounded by " << near;
    }
    hint_took_the_twin += bvh.closest(p, twin).face == twin;
  }
  EXPECT_EQ(hint_took_the_twin, 400);  // the case the bound exists for
}

TEST(TriangleBvh, SignsInsideAndOutside) {
  const Mesh m = test::cube(2.0);
  const TriangleBvh bvh(m);
  EXPECT_EQ(bvh.closest(Vec3(1, 1, 1)).sign, -1.0);
  EXPECT_EQ(bvh.closest(Vec3(3, 1, 1)).sign, 1.0);
  // Off a corner the nearest point is a vertex: the pseudo-normal gets it right.
  EXPECT_EQ(bvh.closest(Vec3(2.5, 2.5, 2.5)).sign, 1.0);
  EXPECT_EQ(bvh.closest(Vec3(2.5, 2.5, 1.0)).sign, 1.0);  // off an edge
  EXPECT_EQ(bvh.closest(Vec3(1.9, 1.9, 1.9)).sign, -1.0);
  EXPECT_NEAR(bvh.closest(Vec3(2.5, 2.5, 2.5)).distance, std::sqrt(0.75), 1e-12);
}

TEST(TriangleBvh, EmptyMesh) {
  const TriangleBvh bvh(Mesh{});
  EXPECT_EQ(bvh.face_count(), 0u);
  EXPECT_TRUE(std::isinf(bvh.closest(Vec3::Zero()).distance));
}

TEST(FaceWalker, ReachesTheNearestPointOfAConvexSurface) {
  Mesh m = test::icosphere(3, 2.0);
  // An ellipsoid: seen from outside a convex surface, every local minimum of the distance is the
  // nearest point (from inside, each face nearby is one).
  for (Vec3& p : m.positions) p.x() *= 1.7;
  const TriangleBvh bvh(m);
  const FaceWalker walker(m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<std::uint32_t> face(0, static_cast<std::uint32_t>(m.faces.size() - 1));
  int interior = 0;
  for (int i = 0; i < 300; ++i) {
    const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
    const bool outside = i % 2 == 0;
    const Vec3 p =
        Vec3(1.7, 1.0, 1.0).cwiseProduct(dir) * 2.0 * (1.0 + (outside ? 0.05 : -0.05) * std::abs(u(rng)));
    const ClosestPoint exact = bvh.closest(p);
    ClosestPoint walked;  // from anywhere outside; inside from the face the tree found
    const std::uint32_t start = outside ? face(rng) : exact.face;
    ASSERT_TRUE(walker.walk(p, start, walked, 1000));
    EXPECT_NEAR(walked.distance, exact.distance, 1e-9);
    EXPECT_LT((walked.point - exact.point).norm(), 1e-6);
    EXPECT_NEAR(walked.barycentric.sum(), 1.0, 1e-12);
    interior += walked.barycentric.minCoeff() > 0;
  }
  EXPECT_GT(interior, 200);  // most points project inside a face; the others end on its edges
}

TEST(FaceWalker, StopsAtALocalMinimumAndRefusesWhatItCannotWalk) {
  // Two parallel squares (1 apart), each of two triangles, sharing no vertex: a walk stays on the
  // sheet it starts on, however near the other.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.faces = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}};
  const FaceWalker walker(m);
  const Vec3 p(0.7, 0.2, 0.9);  // 0.1 from the upper square, 0.9 from the lower
  ClosestPoint c;
  ASSERT_TRUE(walker.walk(p, 1, c));
  EXPECT_NEAR(c.distance, 0.9, 1e-12);  // the lower sheet's nearest point, reached from its other triangle
  EXPECT_EQ(c.face, 0u);
  ASSERT_TRUE(walker.walk(p, 3, c));
  EXPECT_NEAR(c.distance, 0.1, 1e-12);
  EXPECT_EQ(c.face, 2u);
  EXPECT_FALSE(walker.walk(p, 1, c, /*max_steps=*/0));  // it would have to move
  EXPECT_TRUE(walker.walk(p, 0, c, /*max_steps=*/0));   // already there
  EXPECT_FALSE(walker.walk(p, 4, c));                   // no such face
  // A face with a corner out of range is never a start.
  Mesh bad = m;
  bad.faces.push_back({0, 1, 99});
  EXPECT_FALSE(FaceWalker(bad).walk(p, 4, c));
}

TEST(Stats, KnownValues) {
  const DistanceStats s = distance_stats({-1.0, 1.0, 3.0, -3.0});
  EXPECT_DOUBLE_EQ(s.mean, 0.0);
  EXPECT_DOUBLE_EQ(s.mean_abs, 2.0);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(s.stddev, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(s.max_abs, 3.0);
  const DistanceStats big = distance_stats({1e9 + 1, 1e9 - 1});
  EXPECT_NEAR(big.stddev, 1.0, 1e-6);  // no cancellation
}

TEST(Stats, ThePercentileAndTheShareBeyondABound) {
  // 2000 distances: 1997 of magnitude 1, then -5, 7 and 9. The 99.9th percentile (nearest rank:
  // the 1998th smallest magnitude) is 5: two in a thousand lie beyond it.
  std::vector<double> d(1997, 1.0);
  d[10] = -1.0;
  d.insert(d.begin() + 500, -5.0);
  d.push_back(9.0);
  d.insert(d.begin(), 7.0);
  const DistanceStats s = distance_stats(d);
  EXPECT_EQ(s.p999_abs, 5.0);
  EXPECT_EQ(s.max_abs, 9.0);
  EXPECT_DOUBLE_EQ(share_beyond(d, 1.0), 3.0 / 2000.0);
  EXPECT_DOUBLE_EQ(share_beyond(d, 5.0), 2.0 / 2000.0);
  EXPECT_EQ(share_beyond(d, 9.0), 0.0);
  EXPECT_EQ(share_beyond({}, 1.0), 0.0);
  EXPECT_EQ(distance_stats({-4.0}).p999_abs, 4.0);  // one value: itself
}

TEST(Sampling, DeterministicAreaProportionalOnTheSurface) {
  const Mesh m = test::cube(2.0);
  SamplingOptions o;
  o.count = 12000;
  const SurfaceSamples a = sample_surface(m, o), b = sample_surface(m, o);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NEAR(static_cast<double>(a.points.size()), 12000.0, 300.0);
  std::size_t top = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    const Vec3& p = a.points[i];
    const double to_surface = std::min({p.x(), 2 - p.x(), p.y(), 2 - p.y(), p.z(), 2 - p.z()});
    EXPECT_NEAR(to_surface, 0.0, 1e-12);
    top += p.z() == 2.0;
  }
  EXPECT_NEAR(static_cast<double>(top) / static_cast<double>(a.points.size()), 1.0 / 6.0, 0.02);
  o.seed = 2;
  EXPECT_NE(sample_surface(m, o).points, a.points);
  o.density = 100.0;  // 24 area units
  EXPECT_NEAR(static_cast<double>(sample_surface(m, o).points.size()), 2400.0, 150.0);
}

TEST(PointTree, NearestMatchesBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> points(2000);
  for (Vec3& p : points) p = Vec3(u(rng), u(rng), u(rng));
  const PointTree tree(points);
  EXPECT_EQ(tree.size(), points.size());
  for (int q = 0; q < 300; ++q) {
    const Vec3 p(1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng));
    std::size_t best = 0;
    for (std::size_t i = 1; i < points.size(); ++i)
      if ((points[i] - p).squaredNorm() < (points[best] - p).squaredNorm()) best = i;
    const PointTree::Nearest n = tree.nearest(p);
    EXPECT_EQ(n.index, best);
    EXPECT_DOUBLE_EQ(n.squared_distance, (points[best] - p).squaredNorm());
  }
  EXPECT_EQ(tree.nearest(points[123]).index, 123u);
  EXPECT_EQ(tree.nearest(points[123]).squared_distance, 0.0);
}

TEST(PointTree, EmptySetIsAnError) {
  const std::vector<Vec3> none;
  const PointTree tree(none);
  EXPECT_THROW((void)tree.nearest(Vec3::Zero()), MeshError);
}

TEST(CloudToMesh, SignedDistancesToACube) {
  const Mesh cube = test::cube(2.0);  // [0, 2]^3
  const TriangleBvh bvh(cube);
  const std::vector<Vec3> points = {Vec3(1, 1, 2.5), Vec3(1, 1, 1.75), Vec3(-0.3, 1, 1), Vec3(3, 3, 2)};
  const CloudToMesh c = cloud_to_mesh(points, bvh);
  ASSERT_EQ(c.distances.size(), 4u);
  EXPECT_NEAR(c.distances[0], 0.5, 1e-12);
  EXPECT_NEAR(c.distances[1], -0.25, 1e-12);
  EXPECT_NEAR(c.distances[2], 0.3, 1e-12);
  EXPECT_NEAR(c.distances[3], std::sqrt(2.0), 1e-12);  // nearest point: the edge x = y = 2
  EXPECT_EQ(c.stats.count, 4u);
  EXPECT_NEAR(c.stats.max_abs, std::sqrt(2.0), 1e-12);
  const CloudToMesh exact = cloud_to_mesh(points, bvh, SignRule::pseudo_normal);
  EXPECT_NEAR(exact.distances[1], -0.25, 1e-12);
  EXPECT_NEAR(exact.distances[3], std::sqrt(2.0), 1e-12);
  const Mesh empty;
  EXPECT_THROW(cloud_to_mesh(points, TriangleBvh(empty)), MeshError);
}

}  // namespace
}  // namespace tempomesh
