// Smoothing a group's trajectories (track/smooth.h): along the surface freely, across it at most
// the limit; the key never moves.
#include "tempomesh/track/smooth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace tempomesh {
namespace {

TEST(Smooth, MovesAlongTheSurfaceAndAtMostTheLimitAcrossIt) {
  // One vertex, normal +z; six frames after the key. Along x it moves at a
  // constant speed with a jitter of +-0.3; along z (across the surface) it
  // jitters by +-1.
  const std::vector<Vec3> key = {Vec3::Zero()};
  std::vector<std::vector<Vec3>> frames, normals;
  for (int t = 1; t <= 6; ++t) {
    const double jitter = t % 2 == 0 ? 1.0 : -1.0;
    frames.push_back({Vec3(0.5 * t + 0.3 * jitter, 0.0, jitter)});
    normals.push_back({Vec3::UnitZ()});
  }
  const std::vector<std::vector<Vec3>> input = frames;
  constexpr double kLimit = 0.25;
  smooth_along_surface(key, frames, normals, kLimit);
  ASSERT_EQ(frames.size(), input.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const Vec3 d = frames[t][0] - input[t][0];
    EXPECT_LE(std::abs(d.z()), kLimit + 1e-12) << "frame " << t + 1;
    EXPECT_GT(std::abs(d.z()), 0.0) << "frame " << t + 1;  // the jitter is pulled in, up to the limit
    EXPECT_EQ(d.y(), 0.0);
  }
  // Where the five-frame window lies inside the group (frames 3 and 4) the
  // binomial filter keeps the constant speed and removes the alternating
  // jitter (1 - 4 + 6 - 4 + 1 = 0), along the surface entirely, across it up
  // to the limit.
  for (std::size_t t = 2; t + 2 < frames.size(); ++t) {
    EXPECT_NEAR(frames[t][0].x(), 0.5 * static_cast<double>(t + 1), 1e-12) << "frame " << t + 1;
    EXPECT_NEAR(std::abs(frames[t][0].z() - input[t][0].z()), kLimit, 1e-12) << "frame " << t + 1;
  }
  // A part moving at a steady speed is not held back anywhere, at the group's ends either
  // (the window's mean there would put the last frames behind by a share of the speed).
  std::vector<std::vector<Vec3>> steady;
  for (int t = 1; t <= 6; ++t) steady.push_back({Vec3(20.0 * t, 0.0, 0.0)});
  const std::vector<std::vector<Vec3>> steady_input = steady;
  smooth_along_surface(key, steady, normals, kLimit);
  for (std::size_t t = 0; t < steady.size(); ++t)
    EXPECT_NEAR((steady[t][0] - steady_input[t][0]).norm(), 0.0, 1e-12) << "frame " << t + 1;
  // The key is a sample of the window but never moves; a group of one frame is left alone.
  std::vector<std::vector<Vec3>> one = {input[0]};
  smooth_along_surface(key, one, {normals[0]}, kLimit);
  EXPECT_EQ(one[0][0], input[0][0]);
}

}  // namespace
}  // namespace tempomesh
