#include "tempomesh/deform/deform.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/eval/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <functional>

namespace tempomesh {
namespace {

/// A bar 4 x 1 x 1 (x along its length), squares of 0.125.
Mesh bar() {
  Mesh m = test::box(4.0, 1.0, 1.0, 0.125);
  for (Vec3& p : m.positions) p -= Vec3(2.0, 0.5, 0.5);
  return m;
}

Mesh warped(const Mesh& m, const std::function<Vec3(const Vec3&)>& f) {
  Mesh out = m;
  for (Vec3& p : out.positions) p = f(p);
  return out;
}

/// Bends the bar by `angle` (radians) over its length: x runs along an arc.
Vec3 bend(const Vec3& p, double angle) {
  const double radius = 4.0 / angle;
  const double a = p.x() / radius;
  return {(radius - p.y()) * std::sin(a), radius - (radius - p.y()) * std::cos(a), p.z()};
}

Vec3 twist(const Vec3& p, double angle) {
  const double a = angle * (p.x() + 2.0) / 4.0;
  return {p.x(), std::cos(a) * p.y() - std::sin(a) * p.z(), std::sin(a) * p.y() + std::cos(a) * p.z()};
}

struct Outcome {
  double mean_error = 0.0;  // against the true positions (vertex i of the warped copy)
  double c2m_mean_abs = 0.0;
  DeformReport report;
};

Outcome deform_to(const Mesh& key, const Mesh& target, const DeformOptions& o = {}) {
  KeyFrameDeformer d(key, o);
  const TriangleBvh bvh(target);
  Outcome out;
  const std::vector<Vec3> x = d.deform(target, bvh, &out.report);
  EXPECT_EQ(x.size(), key.positions.size());
  for (std::size_t v = 0; v < x.size(); ++v) {
    EXPECT_TRUE(x[v].allFinite());
    out.mean_error += (x[v] - target.positions[v]).norm();
  }
  out.mean_error /= static_cast<double>(x.size());
  out.c2m_mean_abs = cloud_to_mesh(x, bvh).stats.mean_abs;
  return out;
}

TEST(Deform, FollowsABend) {
  const Mesh key = bar();
  const Mesh target = warped(key, [](const Vec3& p) { return bend(p, M_PI / 3); });  // 60 degrees
  const Outcome r = deform_to(key, target);
  EXPECT_LT(r.mean_error, 0.04);  // 1 % of the bar's length
  EXPECT_LT(r.c2m_mean_abs, 0.005);
  EXPECT_EQ(r.report.folded_faces, 0u);
  EXPECT_TRUE(r.report.converged) << r.report.iterations << " rounds, fit rms " << r.report.fit_rms
                                  << ", mean error " << r.mean_error;
}

TEST(Deform, FollowsATwist) {
  const Mesh key = bar();
  const Mesh target = warped(key, [](const Vec3& p) { return twist(p, M_PI / 3); });
  const Outcome r = deform_to(key, target);
  EXPECT_LT(r.mean_error, 0.04);
  EXPECT_LT(r.c2m_mean_abs, 0.005);
  EXPECT_EQ(r.report.folded_faces, 0u);
}

TEST(Deform, FollowsAScaleAndWarmStartsTheNextFrame) {
  const Mesh key = bar();
  KeyFrameDeformer d(key);
  // Frame 1: 10 % larger; frame 2: 20 % larger, from frame 1's state.
  for (double s : {1.1, 1.2}) {
    const Mesh target = warped(key, [s](const Vec3& p) { return Vec3(s * p); });
    const TriangleBvh bvh(target);
    DeformReport rep;
    const std::vector<Vec3> x = d.deform(target, bvh, &rep);
    double err = 0.0;
    for (std::size_t v = 0; v < x.size(); ++v) err += (x[v] - target.positions[v]).norm();
    EXPECT_LT(err / static_cast<double>(x.size()), 0.03) << s;
    EXPECT_LT(cloud_to_mesh(x, bvh).stats.mean_abs, 0.005) << s;
    EXPECT_EQ(rep.folded_faces, 0u);
  }
  EXPECT_GT(d.node_count(), 10u);
}

TEST(Deform, StartsFromAGivenTransform) {
  const Mesh key = bar();
  Similarity s;
  s.rotation = Eigen::AngleAxisd(2.0, Vec3(0, 0, 1))
                   .toRotationMatrix();  // 115 degrees: too far for closest points alone
  s.translation = Vec3(1, 2, 3);
  const Mesh target = warped(key, [&](const Vec3& p) { return s.apply(p); });
  KeyFrameDeformer d(key);
  d.set_transform(s);
  const TriangleBvh bvh(target);
  DeformReport rep;
  const std::vector<Vec3> x = d.deform(target, bvh, &rep);
  double err = 0.0;
  for (std::size_t v = 0; v < x.size(); ++v) err += (x[v] - target.positions[v]).norm();
  EXPECT_LT(err / static_cast<double>(x.size()), 0.01);
}

TEST(Deform, Errors) {
  EXPECT_THROW(KeyFrameDeformer(Mesh{}), MeshError);
  KeyFrameDeformer d(bar());
  const Mesh empty;
  const TriangleBvh bvh(bar());
  EXPECT_THROW(d.deform(empty, bvh), MeshError);
  EXPECT_THROW(d.set_landmarks({0, 1}, {Vec3::Zero()}), MeshError);      // counts differ
  EXPECT_THROW(d.set_landmarks({1u << 30}, {Vec3::Zero()}), MeshError);  // no such vertex
}

TEST(Deform, LandmarksPullTheKeyWhereClosestPointsCannot) {
  // The bar turned end over end (180 degrees about z): from where the key is, closest
  // points pair each half with itself; two landmarks at the ends say where they went.
  const Mesh key = bar();
  const Eigen::Matrix3d half_turn = Eigen::AngleAxisd(M_PI, Vec3(0, 0, 1)).toRotationMatrix();
  const Mesh target = warped(key, [&](const Vec3& p) { return Vec3(half_turn * p); });
  std::uint32_t lo = 0, hi = 0;
  for (std::uint32_t v = 0; v < key.positions.size(); ++v) {
    if (key.positions[v].x() < key.positions[lo].x()) lo = v;
    if (key.positions[v].x() > key.positions[hi].x()) hi = v;
  }
  const TriangleBvh bvh(target);
  auto error_of = [&](const std::vector<Vec3>& x) {
    double e = 0.0;
    for (std::size_t v = 0; v < x.size(); ++v) e += (x[v] - target.positions[v]).norm();
    return e / static_cast<double>(x.size());
  };
  KeyFrameDeformer with(key), without(key);
  with.set_landmarks({lo, hi}, {target.positions[lo], target.positions[hi]});
  const double e_with = error_of(with.deform(target, bvh)), e_without = error_of(without.deform(target, bvh));
  EXPECT_LT(e_with, 0.05);
  EXPECT_GT(e_without, 1.0);
}

}  // namespace
}  // namespace tempomesh
