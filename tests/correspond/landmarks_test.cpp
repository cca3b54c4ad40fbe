#include "tempomesh/correspond/landmarks.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

namespace tempomesh {
namespace {

using test::kSpike;
using test::starfish;

TEST(Landmarks, EdgeGraphDistancesAreMetricAndAtLeastEuclidean) {
  const Mesh m = test::box(4.0, 1.0, 1.0, 0.25);
  const std::vector<double> d0 = edge_graph_distances(m, 0);
  EXPECT_EQ(d0[0], 0.0);
  for (std::uint32_t v = 0; v < m.positions.size(); ++v)
    EXPECT_GE(d0[v] + 1e-12, (m.positions[v] - m.positions[0]).norm());
  const auto far = static_cast<std::uint32_t>(std::max_element(d0.begin(), d0.end()) - d0.begin());
  EXPECT_NEAR(edge_graph_distances(m, far)[0], d0[far], 1e-9);  // symmetric
  EXPECT_GT(d0[far], 4.0);                                      // across the bar's length at least
  EXPECT_THROW(edge_graph_distances(m, static_cast<std::uint32_t>(m.positions.size())), MeshError);
}

TEST(Landmarks, ExtremitiesAreTheSpikeTips) {
  const Mesh m = starfish();
  const GeodesicLandmarks l = geodesic_extremities(m, 4);
  ASSERT_EQ(l.vertex.size(), 4u);
  // One landmark on each spike, in its outer half.
  const double* len = test::kSpikeLength;
  for (int i = 0; i < 4; ++i) {
    int on = 0;
    for (std::uint32_t v : l.vertex) {
      const Vec3& p = m.positions[v];
      on += p.normalized().dot(kSpike[i]) > 0.8 && p.norm() > 1.0 + 0.5 * len[i];
    }
    EXPECT_EQ(on, 1) << "spike " << i;
  }
  EXPECT_EQ(l.distance.rows(), 4);
  EXPECT_NEAR(l.distance(0, 1), l.distance(1, 0), 1e-9);
  EXPECT_THROW(geodesic_extremities(Mesh{}, 3), MeshError);
}

TEST(Landmarks, MatchingRecoversAPermutation) {
  // b: a's five landmarks shuffled, plus two that fit nowhere; distances stretched by 3 %.
  GeodesicLandmarks a;
  const Vec3 p[5] = {{0, 0, 0}, {4, 0, 0}, {0, 2.5, 0}, {1, 1, 3}, {-2, 1, -1}};
  a.vertex = {10, 11, 12, 13, 14};
  a.distance.resize(5, 5);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) a.distance(i, j) = (p[i] - p[j]).norm();
  const int perm[7] = {3, 0, 6, 4, 1, 2, 5};  // b's slot i holds a's landmark perm[i] (5, 6: extra)
  const Vec3 extra[2] = {{9, 9, 9}, {-7, 3, 5}};
  GeodesicLandmarks b;
  b.distance.resize(7, 7);
  auto point = [&](int i) { return perm[i] < 5 ? p[perm[i]] : extra[perm[i] - 5]; };
  for (int i = 0; i < 7; ++i) {
    b.vertex.push_back(static_cast<std::uint32_t>(100 + perm[i]));
    for (int j = 0; j < 7; ++j) b.distance(i, j) = 1.03 * (point(i) - point(j)).norm();
  }
  const std::vector<LandmarkMatch> m = match_landmarks(a, b, 3);
  ASSERT_EQ(m.size(), 3u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(m[0].target[i], 100 + (m[0].source[i] - 10)) << i;
  EXPECT_LT(m[0].cost, 0.02);
  EXPECT_LE(m[0].cost, m[1].cost);
  EXPECT_LE(m[1].cost, m[2].cost);
  EXPECT_GT(m[1].cost, 2 * m[0].cost);
  EXPECT_THROW(match_landmarks(b, a, 1), MeshError);  // more landmarks in the first set
}

}  // namespace
}  // namespace tempomesh
