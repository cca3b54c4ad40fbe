// Butterfly subdivision (core/subdivide.h): the scheme interpolates, approaches the smooth
// surface, keeps boundaries and UV charts, and repeats by level.
#include "tempomesh/core/subdivide.h"

#include "support/shapes.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace tempomesh {
namespace {

TEST(Subdivide, LevelsRepeatTheScheme) {
  const Mesh m = test::icosphere(1);
  const Mesh none = subdivide_butterfly(m, 0);
  EXPECT_EQ(none.faces, m.faces);
  EXPECT_EQ(none.positions, m.positions);
  const Mesh two = subdivide_butterfly(m, 2);
  EXPECT_EQ(two.faces.size(), 16 * m.faces.size());
  EXPECT_EQ(two.positions, subdivide_butterfly(subdivide_butterfly(m)).positions);
  EXPECT_THROW(subdivide_butterfly(m, kMaxSubdivisionLevels + 1), Error);
  EXPECT_THROW(subdivide_butterfly(m, -1), Error);
}

TEST(Subdivide, ButterflyKeepsVerticesAndApproachesTheSmoothSurface) {
  const Mesh coarse = test::icosphere(2);
  const Mesh fine = subdivide_butterfly(coarse);
  const std::size_t edges = coarse.faces.size() * 3 / 2;
  ASSERT_EQ(fine.positions.size(), coarse.positions.size() + edges);
  ASSERT_EQ(fine.faces.size(), 4 * coarse.faces.size());
  for (std::size_t v = 0; v < coarse.positions.size(); ++v) EXPECT_EQ(fine.positions[v], coarse.positions[v]);
  // The new points lie much closer to the unit sphere than the edges' midpoints do.
  double worst_mid = 0.0, worst_new = 0.0;
  for (const Tri& t : coarse.faces)
    worst_mid = std::max(worst_mid, 1.0 - (0.5 * (coarse.positions[t[0]] + coarse.positions[t[1]])).norm());
  for (std::size_t v = coarse.positions.size(); v < fine.positions.size(); ++v)
    worst_new = std::max(worst_new, std::abs(1.0 - fine.positions[v].norm()));
  EXPECT_LT(worst_new, 0.25 * worst_mid);
  validate(fine, "subdivided sphere");
  // A boundary edge gets its midpoint; UVs are split on their own edges.
  const Mesh g = test::grid(4);
  const Mesh gf = subdivide_butterfly(g);
  EXPECT_EQ(gf.uv_faces.size(), gf.faces.size());
  EXPECT_EQ(gf.uvs.size(), gf.positions.size());  // the grid's UVs are per vertex
  for (const Vec3& q : gf.positions) EXPECT_NEAR(q.z(), 0.0, 1e-15);
  const Mesh cube = subdivide_butterfly(test::cube(1.0, true));
  validate(cube, "subdivided cube");
  EXPECT_EQ(cube.uv_faces.size(), 48u);
}

}  // namespace
}  // namespace tempomesh
