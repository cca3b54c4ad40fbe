#include "tempomesh/core/mesh.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <gtest/gtest.h>

#include <limits>

namespace tempomesh {
namespace {

TEST(Validate, AcceptsWellFormedMeshes) {
  EXPECT_NO_THROW(validate(test::cube(), "cube"));
  EXPECT_NO_THROW(validate(test::cube(1.0, true), "cube"));
  EXPECT_NO_THROW(validate(test::grid(3), "grid"));
}

TEST(Validate, RejectsEmptyMeshes) {
  Mesh m;
  EXPECT_THROW(validate(m, "x"), MeshError);
  m.positions.emplace_back(0, 0, 0);
  EXPECT_THROW(validate(m, "x"), MeshError);
}

TEST(Validate, NamesTheSourceAndTheElement) {
  Mesh m = test::cube();
  m.positions[5].y() = std::numeric_limits<double>::quiet_NaN();
  try {
    validate(m, "frame.obj");
    FAIL() << "NaN accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("frame.obj"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("vertex 5"), std::string::npos);
  }
}

TEST(Validate, RejectsBadIndicesAndAttributeSizes) {
  Mesh m = test::cube();
  m.faces[3][1] = 8;
  EXPECT_THROW(validate(m, "x"), MeshError);
  m = test::cube();
  m.faces[0] = {1, 1, 2};
  EXPECT_THROW(validate(m, "x"), MeshError);
  m = test::cube(1.0, true);
  m.uv_faces.pop_back();
  EXPECT_THROW(validate(m, "x"), MeshError);
  m = test::cube(1.0, true);
  m.uv_faces[2][0] = 24;
  EXPECT_THROW(validate(m, "x"), MeshError);
  m = test::cube();
  m.positions[0].x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(validate(m, "x"), MeshError);
}

TEST(Geometry, CubeMeasures) {
  const Mesh m = test::cube(2.0);
  const BoundingBox box = bounding_box(m);
  EXPECT_EQ(box.min, Vec3(0, 0, 0));
  EXPECT_EQ(box.max, Vec3(2, 2, 2));
  EXPECT_DOUBLE_EQ(box.diagonal(), std::sqrt(12.0));
  EXPECT_DOUBLE_EQ(surface_area(m), 24.0);
  const EdgeStats e = edge_stats(m);
  EXPECT_EQ(e.count, 18u);  // 12 cube edges + 6 face diagonals
  EXPECT_DOUBLE_EQ(e.min, 2.0);
  EXPECT_DOUBLE_EQ(e.max, 2.0 * std::sqrt(2.0));
}

TEST(Geometry, NormalsPointOutwards) {
  const Mesh m = test::icosphere(2, 3.0);
  const auto fn = face_normals(m);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const Vec3 c =
        (m.positions[m.faces[f][0]] + m.positions[m.faces[f][1]] + m.positions[m.faces[f][2]]) / 3.0;
    EXPECT_GT(fn[f].dot(c.normalized()), 0.95);
    EXPECT_NEAR(fn[f].norm(), 1.0, 1e-12);
  }
  const auto vn = vertex_normals(m);
  for (std::size_t v = 0; v < m.positions.size(); ++v)
    EXPECT_GT(vn[v].dot(m.positions[v].normalized()), 0.99);
}

TEST(Geometry, SphereAreaConverges) {
  const Mesh m = test::icosphere(4, 1.0);
  EXPECT_NEAR(surface_area(m), 4.0 * M_PI, 0.02 * 4.0 * M_PI);
  EXPECT_LT(surface_area(m), 4.0 * M_PI);  // inscribed
}

TEST(Geometry, DegenerateFaceHasZeroNormal) {
  Mesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  m.faces = {{0, 1, 2}};
  EXPECT_EQ(face_normals(m)[0], Vec3::Zero());
  EXPECT_DOUBLE_EQ(surface_area(m), 0.0);
}

TEST(Geometry, TriangleAngles) {
  const auto [lo, hi] = triangle_angle_range(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, std::sqrt(0.75), 0));
  EXPECT_NEAR(lo, M_PI / 3, 1e-12);
  EXPECT_NEAR(hi, M_PI / 3, 1e-12);
  const auto [rlo, rhi] = triangle_angle_range(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  EXPECT_NEAR(rlo, M_PI / 4, 1e-12);
  EXPECT_NEAR(rhi, M_PI / 2, 1e-12);
  const auto [dlo, dhi] = triangle_angle_range(Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(0, 1, 0));
  EXPECT_EQ(dlo, 0.0);  // a corner with a zero-length side
  EXPECT_LE(dhi, M_PI);
}

TEST(Geometry, UnitsGuess) {
  EXPECT_STREQ(guess_units(1.9), "m");
  EXPECT_STREQ(guess_units(190.0), "cm");
  EXPECT_STREQ(guess_units(1900.0), "mm");
  EXPECT_STREQ(guess_units(1e-4), "unknown");
}

}  // namespace
}  // namespace tempomesh
