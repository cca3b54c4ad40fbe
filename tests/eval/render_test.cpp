// The software rasterizer behind `eval --picture`: framing, depth order,
// texture look-up, views and the side-by-side layout.
#include "tempomesh/eval/render.h"
#include "tempomesh/core/error.h"

#include "support/shapes.h"

#include <gtest/gtest.h>

namespace tempomesh {
namespace {

Image halves() {  // left half red, right half blue (in u)
  Image im(32, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) im.set(x, y, x < 16 ? Rgb{250, 0, 0} : Rgb{0, 0, 250});
  return im;
}

/// A unit square in z = `z` facing +Z, UVs over [0, 1]^2.
Mesh square(double z, double x0 = 0.0) {
  Mesh m;
  m.positions = {{x0, 0, z}, {x0 + 1, 0, z}, {x0 + 1, 1, z}, {x0, 1, z}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.uv_faces = m.faces;
  return m;
}

TEST(Render, FramesTheMeshAndLooksTheTextureUp) {
  RenderOptions o;
  o.height = 100;
  const Image im = render_textured(square(0.0), halves(), o);
  EXPECT_EQ(im.height, 100);
  EXPECT_NEAR(im.width, 100, 2);               // a square box: a square picture
  EXPECT_EQ(im.at(25, 50), (Rgb{250, 0, 0}));  // u < 1/2 on the left
  EXPECT_EQ(im.at(75, 50), (Rgb{0, 0, 250}));
  EXPECT_EQ(im.at(1, 1), (Rgb{255, 255, 255}));  // the margin
  // From the back, left and right swap.
  o.view = RenderView::back;
  const Image back = render_textured(square(0.0), halves(), o);
  EXPECT_EQ(back.at(25, 50), (Rgb{0, 0, 250}));
}

TEST(Render, TheNearerSurfaceHidesTheFarther) {
  Mesh both = square(0.0);
  const Mesh front = square(1.0);
  Mesh shifted = front;
  for (auto& uv : shifted.uvs) uv.x() = 0.75;  // all blue
  const auto base = static_cast<std::uint32_t>(both.positions.size());
  const auto uv_base = static_cast<std::uint32_t>(both.uvs.size());
  for (const Vec3& p : shifted.positions) both.positions.push_back(p);
  for (const Vec2& uv : shifted.uvs) both.uvs.push_back(uv);
  for (const Tri& t : shifted.faces) both.faces.push_back({t[0] + base, t[1] + base, t[2] + base});
  for (const Tri& t : shifted.uv_faces)
    both.uv_faces.push_back({t[0] + uv_base, t[1] + uv_base, t[2] + uv_base});
  RenderOptions o;
  o.height = 64;
  // Looking along -Z the square at z = 1 (blue) is in front; from the back, the red one.
  EXPECT_EQ(render_textured(both, halves(), o).at(16, 32), (Rgb{0, 0, 250}));
  o.view = RenderView::back;
  EXPECT_EQ(render_textured(both, halves(), o).at(48, 32), (Rgb{250, 0, 0}));
}

TEST(Render, OneBoxFramesTwoPicturesAlikeAndSideBySideKeepsThem) {
  RenderOptions o;
  o.height = 80;
  o.box_min = Vec3(0, 0, 0);
  o.box_max = Vec3(2, 1, 0);
  const Image a = render_textured(square(0.0), halves(), o),
              b = render_textured(square(0.0, 1.0), halves(), o);
  EXPECT_EQ(a.width, b.width);
  // The square on the right half of the box: its pixels land right of a's.
  EXPECT_EQ(a.at(a.width / 8, 40), (Rgb{250, 0, 0}));
  EXPECT_EQ(b.at(a.width / 8, 40), (Rgb{255, 255, 255}));
  const Image s = side_by_side(a, b, 8);
  EXPECT_EQ(s.width, a.width + 8 + b.width);
  EXPECT_EQ(s.at(a.width + 8 + 3 * b.width / 4 - 5, 40), b.at(3 * b.width / 4 - 5, 40));
  // Untextured: shaded grey by the normal (facing the camera: light).
  const Image grey = render_textured(square(0.0), Image{}, o);
  EXPECT_EQ(grey.at(a.width / 4, 40), (Rgb{240, 240, 240}));
  EXPECT_THROW(parse_render_view("top"), Error);
  EXPECT_THROW(render_textured(Mesh{}, Image{}, o), MeshError);
}

}  // namespace
}  // namespace tempomesh
