// The colour metric: CIEDE2000 against Sharma's published pairs, L*a*b* of
// white and black, and closed forms for constant colours on a textured cube.
#include "tempomesh/eval/colour.h"
#include "tempomesh/core/error.h"

#include "support/shapes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tempomesh {
namespace {

TEST(Colour, Ciede2000MatchesSharmasPairs) {
  // Sharma, Wu and Dalal (2005), Table 1: pairs 1, 2 and 34 and 17.
  EXPECT_NEAR(ciede2000({50.0, 2.6772, -79.7751}, {50.0, 0.0, -82.7485}), 2.0425, 1e-4);
  EXPECT_NEAR(ciede2000({50.0, 3.1571, -77.2803}, {50.0, 0.0, -82.7485}), 2.8615, 1e-4);
  EXPECT_NEAR(ciede2000({2.0776, 0.0795, -1.1350}, {0.9033, -0.0636, -0.5514}), 0.9082, 1e-4);
  EXPECT_NEAR(ciede2000({50.0, 2.5, 0.0}, {73.0, 25.0, -18.0}), 27.1492, 1e-4);
  EXPECT_DOUBLE_EQ(ciede2000({40, 10, -5}, {40, 10, -5}), 0.0);
}

TEST(Colour, LabOfWhiteAndBlack) {
  const Vec3 w = srgb_to_lab({255, 255, 255}), k = srgb_to_lab({0, 0, 0});
  EXPECT_NEAR(w[0], 100.0, 1e-3);
  EXPECT_NEAR(w[1], 0.0, 1e-2);
  EXPECT_NEAR(w[2], 0.0, 1e-2);
  EXPECT_NEAR(k[0], 0.0, 1e-9);
}

Image constant(int size, const Rgb& c) {
  Image im(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) im.set(x, y, c);
  return im;
}

TEST(Colour, ConstantColourShiftGivesTheFormulasPsnr) {
  const Mesh cube = test::cube(1.0, true);
  ASSERT_FALSE(cube.uv_faces.empty());
  const Image ref = constant(32, {100, 150, 200}), shifted = constant(32, {110, 150, 200});
  ColourOptions o;
  o.sampling.count = 5000;
  const ColourComparison c = compare_colour(cube, ref, cube, shifted, o);
  // BT.709: dY = 0.2126 dR, dCb = -dY / 1.8556, dCr = (dR - dY) / 1.5748.
  const double dy = 0.2126 * 10.0, dcb = -dy / 1.8556, dcr = (10.0 - dy) / 1.5748;
  auto psnr = [](double d) { return 10.0 * std::log10(255.0 * 255.0 / (d * d)); };
  for (const ColourDirection* d : {&c.ref_to_test, &c.test_to_ref}) {
    EXPECT_GT(d->samples, 4000u);
    EXPECT_NEAR(d->psnr[0], psnr(dy), 1e-6);
    EXPECT_NEAR(d->psnr[1], psnr(dcb), 1e-6);
    EXPECT_NEAR(d->psnr[2], psnr(dcr), 1e-6);
    EXPECT_NEAR(d->delta_e, ciede2000(srgb_to_lab({100, 150, 200}), srgb_to_lab({110, 150, 200})), 1e-9);
  }
  EXPECT_NEAR(c.psnr()[0], psnr(dy), 1e-6);
  // Equal colours: no error, reported as 99 dB.
  const ColourComparison same = compare_colour(cube, ref, cube, ref, o);
  EXPECT_EQ(same.psnr()[0], 99.0);
  EXPECT_EQ(same.delta_e(), 0.0);
}

TEST(Colour, LooksColoursUpWhereTheOtherSurfaceIs) {
  // A half-red, half-green atlas on the cube.
  const Mesh cube = test::cube(1.0, true);
  Image a(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) a.set(x, y, x < 32 ? Rgb{255, 0, 0} : Rgb{0, 255, 0});
  ColourOptions o;
  o.sampling.count = 4000;
  // The same mesh and texture: the nearest point is the point itself (up to rounding).
  EXPECT_GT(compare_colour(cube, a, cube, a, o).psnr()[0], 90.0);
  // The test mesh moved along x: its points find the reference's colour of a
  // nearby place, which differs only near the colour boundaries.
  Mesh moved = cube;
  for (Vec3& p : moved.positions) p.x() += 0.02;
  const ColourComparison c = compare_colour(cube, a, moved, a, o);
  EXPECT_LT(c.psnr()[0], 60.0);
  EXPECT_GT(c.psnr()[0], 10.0);
  // The swapped atlas (green where red was) is wrong almost everywhere.
  Image b(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) b.set(x, y, x < 32 ? Rgb{0, 255, 0} : Rgb{255, 0, 0});
  const ColourComparison w = compare_colour(cube, a, cube, b, o);
  EXPECT_LT(w.psnr()[0], c.psnr()[0]);
  EXPECT_GT(w.delta_e(), 50.0);
}

TEST(Colour, PerVertexErrorOfAConstantShiftIsTheFormulasDeltaE) {
  const Mesh cube = test::cube(1.0, true);
  const Image ref = constant(32, {100, 150, 200}), shifted = constant(32, {110, 150, 200});
  const std::vector<double> de = vertex_colour_error(cube, ref, cube, shifted);
  ASSERT_EQ(de.size(), cube.positions.size());
  const double expected = ciede2000(srgb_to_lab({100, 150, 200}), srgb_to_lab({110, 150, 200}));
  for (const double d : de) EXPECT_NEAR(d, expected, 1e-9);
  for (const double d : vertex_colour_error(cube, ref, cube, ref)) EXPECT_EQ(d, 0.0);
  Mesh bare = cube;
  bare.uv_faces.clear();
  EXPECT_THROW((void)vertex_colour_error(bare, ref, cube, ref), MeshError);
  EXPECT_THROW((void)vertex_colour_error(cube, Image(), cube, ref), MeshError);
}

TEST(Colour, MeshesWithoutUvsAreRefused) {
  Mesh plain = test::cube(1.0, true);
  plain.uv_faces.clear();
  const Image im = constant(16, {1, 2, 3});
  EXPECT_THROW(compare_colour(plain, im, test::cube(1.0, true), im), MeshError);
  EXPECT_THROW(compare_colour(test::cube(1.0, true), Image{}, test::cube(1.0, true), im), MeshError);
}

}  // namespace
}  // namespace tempomesh
