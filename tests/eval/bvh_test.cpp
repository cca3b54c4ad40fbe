#include "tempomesh/eval/bvh.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace tempomesh
