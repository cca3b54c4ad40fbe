#include "tempomesh/deform/pose_fit.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/eval/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>

namespace tempomesh {
namespace {

/// The starfish with its longest spike swung by `angle` (radians) about its
/// base: a limb raised, far beyond what closest points follow.
Mesh swung(const Mesh& m, double angle) {
  const Vec3 d = test::kSpike[0];
  const Vec3 pivot = 0.9 * d;
  const Vec3 axis = d.cross(Vec3(0, 0, 1)).normalized();
  Mesh out = m;
  for (Vec3& p : out.positions) {
    const double w = std::clamp((p.dot(d) - 0.9) / 0.4, 0.0, 1.0);
    p = pivot + Eigen::AngleAxisd(w * angle, axis) * (p - pivot);
  }
  return out;
}

double mean_error(const std::vector<Vec3>& x, const Mesh& truth) {
  double e = 0.0;
  for (std::size_t v = 0; v < x.size(); ++v) e += (x[v] - truth.positions[v]).norm();
  return e / static_cast<double>(x.size());
}

TEST(PoseFit, FollowsATurnedBodyWithALimbSwung) {
  // The longest spike swung by 90 degrees, the whole turned by 160 degrees and moved:
  // from where the key is, closest points find nothing right.
  const Mesh key = test::starfish();
  Mesh target = swung(key, 90.0 * M_PI / 180.0);
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(160.0 * M_PI / 180.0, Vec3(0.2, 1, 0.3).normalized()).toRotationMatrix();
  for (Vec3& p : target.positions) p = turn * p + Vec3(1, 2, 3);
  const PoseFit fit = fit_pose(key, target);
  ASSERT_EQ(fit.positions.size(), key.positions.size());
  for (const Vec3& p : fit.positions) ASSERT_TRUE(p.allFinite());
  const TriangleBvh bvh(target);
  const double c2m = cloud_to_mesh(fit.positions, bvh).stats.mean_abs;
  const double err = mean_error(fit.positions, target);
  EXPECT_LT(c2m, 0.01);
  EXPECT_LT(fit.distance, 0.03);  // both ways: the target's spike is covered
  EXPECT_LT(err, 0.25);           // the body's radius is 1, the spikes' lengths 1 to 2
  KeyFrameDeformer plain(key);
  const double plain_err = mean_error(plain.deform(target, bvh), target);
  EXPECT_GT(plain_err, 4.0 * err) << "plain " << plain_err << ", pose fit " << err;
}

TEST(PoseFit, TheCandidatesFittedSideBySideGiveTheSameResultAsOneThread) {
  // The matchings' coarse fits run on the pool side by side: the winner and its
  // positions must not depend on the thread count.
  const Mesh key = test::starfish();
  Mesh target = swung(key, 60.0 * M_PI / 180.0);
  for (Vec3& p : target.positions) p = Eigen::AngleAxisd(2.5, Vec3(0, 0, 1)) * p;
  PoseFitOptions options;
  options.candidates = 3;
  struct Restore {
    ~Restore() { set_thread_count(0); }
  } restore;
  set_thread_count(3);  // one candidate per thread, whatever this machine has
  const PoseFit parallel = fit_pose(key, target, options);
  set_thread_count(1);
  const PoseFit serial = fit_pose(key, target, options);
  EXPECT_EQ(parallel.candidate, serial.candidate);
  EXPECT_EQ(parallel.distance, serial.distance);
  ASSERT_EQ(parallel.positions.size(), serial.positions.size());
  for (std::size_t v = 0; v < serial.positions.size(); ++v)
    ASSERT_EQ(parallel.positions[v], serial.positions[v]) << "vertex " << v;
}

TEST(PoseFit, Errors) {
  EXPECT_THROW(fit_pose(Mesh{}, test::starfish()), MeshError);
  EXPECT_THROW(fit_pose(test::starfish(), Mesh{}), MeshError);
}

}  // namespace
}  // namespace tempomesh
