#include "tempomesh/eval/metrics.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace tempomesh {
namespace {

Mesh moved(Mesh m, const Vec3& d) {
  for (Vec3& p : m.positions) p += d;
  return m;
}

CompareOptions quick() {
  CompareOptions o;
  o.sampling.count = 50000;
  return o;
}

TEST(Compare, MeshAgainstItselfIsZero) {
  const Mesh m = test::icosphere(3, 5.0);
  const Comparison c = compare(m, m, quick());
  EXPECT_EQ(c.c2m.stats.max_abs, 0.0);
  ASSERT_TRUE(c.surface && c.d1 && c.d2);
  EXPECT_LT(c.surface->hausdorff(), 1e-12);
  EXPECT_EQ(c.d1->mse, 0.0);
  EXPECT_TRUE(std::isinf(c.d1->psnr));
}

TEST(Compare, ConcentricSpheres) {
  // Test sphere of radius 1.1 around a finely tessellated unit sphere: +0.1 everywhere.
  const Mesh ref = test::icosphere(5, 1.0);
  const Mesh test = test::icosphere(3, 1.1);
  const Comparison c = compare(ref, test, quick());
  EXPECT_NEAR(c.c2m.stats.mean, 0.1, 1e-3);  // ref is inscribed: vertices are 0.1 to 0.1012 away
  EXPECT_LT(c.c2m.stats.stddev, 1e-3);
  EXPECT_GT(c.c2m.stats.mean, 0.0);  // outside the reference: positive
  // Inside instead: negative.
  const Comparison in = compare(ref, test::icosphere(3, 0.9), quick());
  EXPECT_NEAR(in.c2m.stats.mean, -0.1, 1.5e-3);
  EXPECT_NEAR(c.surface->mean(), 0.1, 5e-3);  // the test's flat faces dip inside radius 1.1
}

TEST(Compare, PlaneOffsetByAKnownDistance) {
  Mesh ref = test::grid(20);
  for (Vec3& p : ref.positions) p *= 10.0;
  const Mesh test = moved(ref, Vec3(0, 0, 0.25));
  const Comparison c = compare(ref, test, quick());
  EXPECT_NEAR(c.c2m.stats.mean, 0.25, 1e-12);
  EXPECT_NEAR(c.c2m.stats.stddev, 0.0, 1e-12);
  EXPECT_NEAR(c.c2m.stats.rms, 0.25, 1e-12);
  EXPECT_NEAR(c.surface->mean(), 0.25, 1e-9);
  EXPECT_NEAR(c.surface->hausdorff(), 0.25, 1e-9);
  // Same samples on both planes (same seed, same triangulation): D1 = D2 = 0.25^2, so
  // PSNR = 10 log10(3 p^2 / 0.0625) with p the diagonal of the 10 x 10 plane.
  const double p = std::sqrt(200.0);
  EXPECT_NEAR(c.d1->mse, 0.0625, 1e-9);
  EXPECT_NEAR(c.d2->mse, 0.0625, 1e-9);
  EXPECT_NEAR(c.d1->psnr, 10 * std::log10(3 * p * p / 0.0625), 1e-6);
  CompareOptions o = quick();
  o.peak = 1.0;
  EXPECT_NEAR(compare(ref, test, o).d1->psnr, 10 * std::log10(3.0 / 0.0625), 1e-6);
  // Below the plane: the normals (+z) make it negative.
  EXPECT_NEAR(compare(ref, moved(ref, Vec3(0, 0, -0.5)), quick()).c2m.stats.mean, -0.5, 1e-12);
  // The PSNR alone gives the same figures.
  const auto [d1, d2] = point_cloud_psnr(ref, test, quick().sampling);
  EXPECT_NEAR(d1.mse, 0.0625, 1e-9);
  EXPECT_NEAR(d2.mse, 0.0625, 1e-9);
  EXPECT_DOUBLE_EQ(d1.psnr, c.d1->psnr);
  EXPECT_NEAR(point_cloud_psnr(ref, test, quick().sampling, 1.0).first.psnr, 10 * std::log10(3.0 / 0.0625),
              1e-6);
}

TEST(Compare, D1SamplingFloorAndPointToSurfacePsnr) {
  // One plane, triangulated two ways (the diagonals of the quads flipped): the same surface,
  // sampled at other points. D1 then measures only the sampling: 10 log10(3 p^2 pi rho), rho
  // the samples per unit area; the point-to-surface PSNR sees the true distance, zero.
  Mesh ref = test::grid(40);
  for (Vec3& p : ref.positions) p *= 10.0;
  Mesh other = ref;
  other.faces.clear();
  const int n = 40;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {  // the other diagonal of every quad
      const auto v = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
      other.faces.push_back({v(x, y), v(x + 1, y), v(x, y + 1)});
      other.faces.push_back({v(x + 1, y), v(x + 1, y + 1), v(x, y + 1)});
    }
  other.uv_faces = other.faces;
  CompareOptions o;
  o.sampling.count = 100000;
  const Comparison c = compare(ref, other, o);
  ASSERT_TRUE(c.d1 && c.surface);
  const double p = std::sqrt(200.0), rho = 100000.0 / 100.0;
  const double floor = 10 * std::log10(3 * p * p * std::numbers::pi * rho);
  EXPECT_NEAR(c.d1->floor, floor, 0.01);
  // The measured D1 is the floor, or a little above: the samples are stratified by face (more
  // even than independent points, whose spacing the floor assumes).
  EXPECT_GT(c.d1->psnr, floor - 0.1);
  EXPECT_LT(c.d1->psnr, floor + 1.0);
  EXPECT_TRUE(std::isinf(c.surface->psnr(c.peak)) || c.surface->psnr(c.peak) > floor + 100);
  EXPECT_TRUE(std::isnan(c.d2->floor));
  // 4x the samples: the floor 6 dB higher.
  o.sampling.count = 400000;
  EXPECT_NEAR(compare(ref, other, o).d1->floor, floor + 10 * std::log10(4.0), 0.01);
  // Offset by 0.25: the point-to-surface PSNR is 10 log10(3 p^2 / 0.25^2) at any sample count.
  o.sampling.count = 20000;
  const Comparison off = compare(ref, moved(other, Vec3(0, 0, 0.25)), o);
  EXPECT_NEAR(off.surface->psnr(off.peak), 10 * std::log10(3 * p * p / 0.0625), 1e-6);
  EXPECT_NEAR(off.surface->psnr(1.0), 10 * std::log10(3.0 / 0.0625), 1e-6);
  // ... and D1 there is the offset's MSE plus the floor's (the model the floor stands for).
  const double floor_mse = 1.0 / (std::numbers::pi * 20000.0 / 100.0);
  EXPECT_GT(off.d1->mse, 0.0625 + 0.5 * floor_mse);
  EXPECT_LT(off.d1->mse, 0.0625 + 1.05 * floor_mse);
  // point_cloud_psnr reports the same floor.
  EXPECT_NEAR(point_cloud_psnr(ref, other, o.sampling).first.floor,
              d1_sampling_floor(20000, 100.0, 20000, 100.0, p), 0.01);
}

TEST(Compare, TranslatedCopy) {
  const Mesh ref = test::icosphere(4, 1.0);
  const Mesh test = moved(ref, Vec3(0.05, 0, 0));
  const Comparison c = compare(ref, test, quick(), &ref);
  // Every vertex moved by exactly 0.05: the correspondence error sees it all,
  // surface distances only the normal component.
  ASSERT_TRUE(c.correspondence);
  EXPECT_NEAR(c.correspondence->mean_abs, 0.05, 1e-12);
  EXPECT_NEAR(c.correspondence->max_abs, 0.05, 1e-12);
  EXPECT_LT(c.c2m.stats.mean_abs, 0.05);
  EXPECT_GT(c.c2m.stats.mean_abs, 0.02);
  EXPECT_NEAR(c.surface->hausdorff(), 0.05, 3e-3);
  EXPECT_NEAR(std::abs(c.c2m.stats.mean), 0.0, 2e-3);  // half in front, half behind
}

TEST(Compare, SlidingIsInvisibleToSurfaceDistanceButNotToCorrespondence) {
  // Rotating a sphere about its centre keeps the surface; only ground truth sees it.
  const Mesh ref = test::icosphere(4, 1.0);
  Mesh spun = ref;
  const Eigen::AngleAxisd r(0.1, Vec3::UnitZ());
  for (Vec3& p : spun.positions) p = r * p;
  const Comparison c = compare(ref, spun, quick(), &ref);
  EXPECT_LT(c.surface->rms(), 0.01);
  EXPECT_GT(c.correspondence->mean_abs, 0.05);
}

TEST(Compare, Errors) {
  const Mesh m = test::cube();
  EXPECT_THROW(compare(Mesh{}, m), MeshError);
  EXPECT_THROW(compare(m, Mesh{}), MeshError);
  const Mesh small = test::icosphere(0);
  EXPECT_THROW(compare(m, m, quick(), &small), MeshError);  // ground truth of the wrong size
}

}  // namespace
}  // namespace tempomesh
