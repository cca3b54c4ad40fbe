// Splitting a mesh's corners at its UV seams (core/seams.h), as the glTF export and the browser's
// decoder both do.
#include "tempomesh/core/seams.h"

#include "support/shapes.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>

#include <set>
#include <utility>

namespace tempomesh {
namespace {

TEST(Seams, OneRenderVertexPerPositionAndUvPairInFirstUseOrder) {
  // Two triangles sharing an edge whose two ends have different UVs on either side: a seam.
  const std::vector<Tri> faces = {{0, 1, 2}, {2, 1, 3}};
  const std::vector<Tri> uv_faces = {{0, 1, 2}, {3, 4, 5}};
  const SeamSplit s = split_uv_seams(faces, uv_faces);
  ASSERT_EQ(s.indices.size(), 6u);
  ASSERT_EQ(s.position.size(), 6u);  // every corner its own (position, UV)
  EXPECT_EQ(s.position, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}));
  EXPECT_EQ(s.uv, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
  // The same edge without a seam: its two ends shared.
  const SeamSplit joined = split_uv_seams(faces, {{0, 1, 2}, {2, 1, 3}});
  EXPECT_EQ(joined.position.size(), 4u);
  EXPECT_EQ(joined.indices, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}));
  // Without UVs, every used position once, in the order the faces first use it.
  const SeamSplit plain = split_uv_seams({{3, 1, 2}, {2, 1, 0}}, {});
  EXPECT_EQ(plain.position, (std::vector<std::uint32_t>{3, 1, 2, 0}));
  EXPECT_EQ(plain.indices, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}));
  EXPECT_THROW((void)split_uv_seams(faces, {{0, 1, 2}}), MeshError);
}

TEST(Seams, ACubesSeamsSplitItsCornersAndEveryFaceKeepsItsUvs) {
  const Mesh cube = test::cube(1.0, true);
  const SeamSplit s = split_uv_seams(cube.faces, cube.uv_faces);
  std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::size_t f = 0; f < cube.faces.size(); ++f)
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t r = s.indices[3 * f + c];
      EXPECT_EQ(s.position[r], cube.faces[f][c]);
      EXPECT_EQ(s.uv[r], cube.uv_faces[f][c]);
      pairs.insert({cube.faces[f][c], cube.uv_faces[f][c]});
    }
  EXPECT_EQ(s.position.size(), pairs.size());
  EXPECT_GT(s.position.size(), cube.positions.size());  // the seams split corners
}

}  // namespace
}  // namespace tempomesh
