#include "tempomesh/correspond/correspond.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace tempomesh {
namespace {

/// An ellipsoid with a bump on +x: no symmetry left for the axis signs.
Mesh lopsided() {
  Mesh m = test::icosphere(3, 1.0);
  for (Vec3& p : m.positions) {
    p = Vec3(2.0 * p.x(), 1.0 * p.y(), 0.5 * p.z());
    if (p.x() > 1.2) p.x() += 0.8 * (p.x() - 1.2);
    if (p.y() > 0.6) p.z() += 0.3 * (p.y() - 0.6);
  }
  return m;
}

Similarity some_motion(double angle_deg, double scale = 1.0) {
  Similarity s;
  s.rotation =
      Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  s.scale = scale;
  s.translation = Vec3(5.0, -2.0, 1.5);
  return s;
}

Mesh moved(const Mesh& m, const Similarity& s) {
  Mesh out = m;
  for (Vec3& p : out.positions) p = s.apply(p);
  return out;
}

TEST(Correspond, FitSimilarityRecoversAKnownMotion) {
  const Mesh m = lopsided();
  const Similarity truth = some_motion(70.0, 1.3);
  const Mesh t = moved(m, truth);
  const Similarity s = fit_similarity(m.positions, t.positions, {}, true);
  EXPECT_NEAR((s.rotation - truth.rotation).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s.scale, 1.3, 1e-9);
  EXPECT_NEAR((s.translation - truth.translation).norm(), 0.0, 1e-9);
  const Similarity rigid = fit_similarity(m.positions, moved(m, some_motion(70.0)).positions, {}, false);
  EXPECT_DOUBLE_EQ(rigid.scale, 1.0);
  EXPECT_NEAR(rigid.rotation.determinant(), 1.0, 1e-12);
  EXPECT_THROW(fit_similarity({Vec3::Zero()}, {Vec3::Zero()}, {}, false), MeshError);
}

TEST(Correspond, ExtremePointsPairUpAlongSharedAxes) {
  const Mesh m = lopsided();
  const ExtremePoints e = extreme_points(m);
  // Largest spread first: the first axis is x (length 4.x), and its ends are the far tips.
  EXPECT_GT(std::abs(e.axes.col(0).x()), 0.99);
  EXPECT_NEAR(std::abs(e.point[0].x() - e.point[1].x()), 4.0 + 0.8 * 0.8, 0.05);
  // Measured along the key's own axes, a frame that did not move has all six in the same places.
  EXPECT_DOUBLE_EQ(extreme_distance_sum(e, extreme_points(m, e.axes)), 0.0);
  // Moved by a translation, each of the six moved by it.
  Similarity s;
  s.translation = Vec3(0.1, 0.0, 0.0);
  EXPECT_NEAR(extreme_distance_sum(e, extreme_points(moved(m, s), e.axes)), 0.6, 1e-9);
}

TEST(Correspond, AlignFindsTheRightAxisSigns) {
  const Mesh m = lopsided();
  for (double angle : {30.0, 100.0, 180.0}) {
    const Similarity truth = some_motion(angle);
    const Mesh t = moved(m, truth);
    const TriangleBvh bvh(t);
    const Alignment a = align(m, t, bvh);
    EXPECT_LT(a.rms, 1e-6) << angle;
    EXPECT_NEAR((a.transform.rotation - truth.rotation).norm(), 0.0, 1e-6) << angle;
  }
  // With scale.
  const Similarity truth = some_motion(150.0, 0.7);
  const Mesh t = moved(m, truth);
  const TriangleBvh bvh(t);
  AlignOptions o;
  o.with_scale = true;
  const Alignment a = align(m, t, bvh, o);
  EXPECT_NEAR(a.transform.scale, 0.7, 1e-6);
  EXPECT_LT(a.rms, 1e-6);
}

TEST(Correspond, RejectsFarMisorientedAndCompetingPairs) {
  const Mesh target = test::grid(10);  // the unit square, normal +z
  const TriangleBvh bvh(target);
  const std::vector<Vec3> fn = face_normals(target);
  const std::vector<Vec3> points = {
      {0.31, 0.42, 0.01},   // kept
      {0.52, 0.52, 2.0},    // too far
      {0.71, 0.23, 0.02},   // normal the wrong way
      {0.90, 0.90, 0.001},  // on target vertex (0.9, 0.9): the nearest claimant
      {0.90, 0.90, 0.2},    // same vertex, 200 times farther: a bad pair
  };
  const std::vector<Vec3> normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, -1}, {0, 0, 1}, {0, 0, 1}};
  CorrespondOptions o;
  o.max_distance = 0.5;
  const Correspondences c = correspond(points, normals, target, bvh, fn, o);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.source[0], 0u);
  EXPECT_EQ(c.source[1], 3u);
  EXPECT_NEAR((c.target[0] - Vec3(0.31, 0.42, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(c.normal[0].z(), 1.0, 1e-12);
  EXPECT_EQ(c.rejected_distance, 1u);
  EXPECT_EQ(c.rejected_normal, 1u);
  EXPECT_EQ(c.rejected_claim, 1u);
  // Welsch weights fall with distance.
  o.sigma = 0.05;
  o.claim_ratio = 0.0;
  const Correspondences w = correspond(points, normals, target, bvh, fn, o);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_GT(w.weight[0], w.weight[2]);
  EXPECT_NEAR(w.weight[2], std::exp(-0.04 / (2 * 0.0025)), 1e-9);
}

}  // namespace
}  // namespace tempomesh
