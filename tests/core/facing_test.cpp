// Which way a figure faces (core/facing.h): a blocky person built of boxes (shoulders wider
// than deep, feet reaching forward of the shins), turned to known directions.
#include "tempomesh/core/facing.h"

#include "support/shapes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tempomesh {
namespace {

/// Appends `part` moved by `offset`.
void add(Mesh& to, const Mesh& part, const Vec3& offset) {
  const auto base = static_cast<std::uint32_t>(to.positions.size());
  for (const Vec3& p : part.positions) to.positions.push_back(p + offset);
  for (const Tri& f : part.faces) to.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
}

/// A figure 1.8 high facing +Z: legs with feet that reach 0.16 forward of them and 0.04
/// behind, a torso and shoulders 0.44 wide and 0.22 deep, arms at the sides, a head; sides
/// of `step` squares.
Mesh figure(double step) {
  Mesh m;
  for (const double x : {-0.12, 0.12}) {
    add(m, test::box(0.1, 0.07, 0.26, step), Vec3(x - 0.05, 0.0, -0.08));               // foot
    add(m, test::box(0.1, 0.8, 0.1, step), Vec3(x - 0.05, 0.07, -0.05));                // leg
    add(m, test::box(0.07, 0.65, 0.08, step), Vec3(x > 0 ? 0.22 : -0.29, 0.8, -0.04));  // arm
  }
  add(m, test::box(0.44, 0.65, 0.22, step), Vec3(-0.22, 0.87, -0.11));  // torso, shoulders
  add(m, test::box(0.18, 0.28, 0.2, step), Vec3(-0.09, 1.52, -0.1));    // head
  return m;
}

Mesh turned(Mesh m, double angle) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, Vec3::UnitY()).toRotationMatrix();
  for (Vec3& p : m.positions) p = r * p;
  return m;
}

double degrees_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

TEST(Facing, AFigureTurnedAnyWayIsFoundFacingItsToes) {
  const Mesh person = figure(0.02);
  for (const double degrees : {0.0, 37.0, 90.0, 150.0, 180.0, -100.0, -20.0}) {
    const double angle = degrees * std::numbers::pi / 180.0;
    const FrontEstimate e = estimate_front(turned(person, angle));
    ASSERT_TRUE(e.found) << degrees;
    const Vec3 truth(std::sin(angle), 0.0, std::cos(angle));
    EXPECT_LT(degrees_between(e.front, truth), 1.0) << degrees;
    EXPECT_NEAR(e.front.y(), 0.0, 1e-12);
    EXPECT_NEAR(e.front.norm(), 1.0, 1e-12);
    EXPECT_GT(e.confidence, 0.01) << degrees;  // the feet's reach over the height: 0.02-0.04
    EXPECT_LT(e.confidence, 0.06) << degrees;
  }
}

TEST(Facing, AFineAndACoarseTriangulationAgree) {
  const FrontEstimate fine = estimate_front(turned(figure(0.01), 0.5));
  const FrontEstimate coarse = estimate_front(turned(figure(0.035), 0.5));
  ASSERT_TRUE(fine.found && coarse.found);
  EXPECT_LT(degrees_between(fine.front, coarse.front), 2.0);
}

TEST(Facing, AFigureMovedAndUpsideAnotherAxisFollowsItsUp) {
  // The same figure lying along +Z (its up), facing -Y: found with that up.
  Mesh lying = figure(0.02);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitX()).toRotationMatrix();
  for (Vec3& p : lying.positions) p = r * p + Vec3(5.0, -3.0, 2.0);
  FrontOptions o;
  o.up = Vec3::UnitZ();
  const FrontEstimate e = estimate_front(lying, o);
  ASSERT_TRUE(e.found);
  EXPECT_LT(degrees_between(e.front, -Vec3::UnitY()), 1.0);
}

TEST(Facing, NoAxisOrNoFeetIsNotFound) {
  // A column as deep as wide: no front-back axis.
  const FrontEstimate column = estimate_front(test::box(0.4, 1.8, 0.4, 0.05));
  EXPECT_FALSE(column.found);
  EXPECT_EQ(column.confidence, 0.0);
  EXPECT_EQ(column.front, Vec3::UnitZ());
  // Nothing at all; a flat sheet (no height); an upright sheet (feet straight under it).
  EXPECT_FALSE(estimate_front(Mesh{}).found);
  Mesh flat = test::grid(4);
  for (Vec3& p : flat.positions) p = Vec3(p.x(), 0.0, p.y());
  EXPECT_FALSE(estimate_front(flat).found);
  EXPECT_FALSE(estimate_front(test::grid(40)).found);
}

}  // namespace
}  // namespace tempomesh
