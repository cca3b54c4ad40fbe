#include "tempomesh/texture/bake.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/spatial/bvh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace tempomesh {
namespace {

/// A smooth colour field on space (0..255 per channel): the exact truth.
Vec3 field(const Vec3& p) {
  return Vec3(127.5 + 120 * std::sin(2.1 * p.x() + 0.3), 127.5 + 120 * std::sin(1.7 * p.y() - 0.8),
              127.5 + 120 * std::cos(1.3 * p.z() + 1.1 * p.x()));
}

/// Gives `m` an atlas of one chart per face, each in its own square cell of a
/// grid over a `size`-texel image: face f in cell order[f]; `mirror` swaps two
/// corners (a mirrored chart). Returns the cell of each face, in texels.
int atlas(Mesh& m, int size, bool reverse, bool mirror) {
  const std::size_t n = m.faces.size();
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const double cell = static_cast<double>(size / cols), margin = 1.5;  // whole texels per cell
  m.uvs.clear();
  m.uv_faces.clear();
  for (std::size_t f = 0; f < n; ++f) {
    const std::size_t c = reverse ? n - 1 - f : f;
    const double x0 = static_cast<double>(c % static_cast<std::size_t>(cols)) * cell,
                 y0 = static_cast<double>(c / static_cast<std::size_t>(cols)) * cell;
    Vec2 t[3] = {
        {x0 + margin, y0 + margin}, {x0 + cell - margin, y0 + margin}, {x0 + margin, y0 + cell - margin}};
    if (mirror) std::swap(t[1], t[2]);
    const auto base = static_cast<std::uint32_t>(m.uvs.size());
    for (const Vec2& q : t) m.uvs.emplace_back(q.x() / size, 1.0 - q.y() / size);
    m.uv_faces.push_back({base, base + 1, base + 2});
  }
  return static_cast<int>(cell);
}

/// The point of face f's plane at texel centre (x, y), by f's UV map extended
/// beyond the triangle (what a texel of f's cell shows), and whether the centre
/// lies inside the triangle.
bool texel_point(const Mesh& m, std::size_t f, int size, int x, int y, Vec3& p) {
  Vec2 t[3];
  for (int k = 0; k < 3; ++k) {
    const Vec2& uv = m.uvs[m.uv_faces[f][static_cast<std::size_t>(k)]];
    t[k] = Vec2(uv.x() * size, (1.0 - uv.y()) * size);
  }
  auto edge = [](const Vec2& a, const Vec2& b, const Vec2& q) {
    return (b.x() - a.x()) * (q.y() - a.y()) - (b.y() - a.y()) * (q.x() - a.x());
  };
  const Vec2 q(x + 0.5, y + 0.5);
  const double area = edge(t[0], t[1], t[2]);
  const double b0 = edge(t[1], t[2], q) / area, b1 = edge(t[2], t[0], q) / area, b2 = 1.0 - b0 - b1;
  const Tri& v = m.faces[f];
  p = b0 * m.positions[v[0]] + b1 * m.positions[v[1]] + b2 * m.positions[v[2]];
  return b0 >= 0 && b1 >= 0 && b2 >= 0;
}

/// The box of face f's UV triangle in texel space (y down): x0, y0, x1, y1.
std::array<double, 4> texel_box(const Mesh& m, std::size_t f, int size) {
  std::array<double, 4> b{1e9, 1e9, -1e9, -1e9};
  for (int k = 0; k < 3; ++k) {
    const Vec2& uv = m.uvs[m.uv_faces[f][static_cast<std::size_t>(k)]];
    b[0] = std::min(b[0], uv.x() * size), b[2] = std::max(b[2], uv.x() * size);
    b[1] = std::min(b[1], (1 - uv.y()) * size), b[3] = std::max(b[3], (1 - uv.y()) * size);
  }
  return b;
}

/// The frame's texture painted from the field: every texel of a face's cell.
Image paint(const Mesh& m, int size, int cell) {
  Image im(size, size);
  const int cols = size / cell;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const Vec2& uv = m.uvs[m.uv_faces[f][0]];
    const int cx = static_cast<int>(uv.x() * size) / cell,
              cy = static_cast<int>((1.0 - uv.y()) * size) / cell;
    (void)cols;
    for (int y = cy * cell; y < (cy + 1) * cell && y < size; ++y) {
      for (int x = cx * cell; x < (cx + 1) * cell && x < size; ++x) {
        Vec3 p;
        (void)texel_point(m, f, size, x, y, p);
        im.set(x, y, to_rgb(field(p)));
      }
    }
  }
  return im;
}

/// Gives `m` a cube-map atlas: six charts, the faces whose centre points most
/// along +-x, +-y or +-z projected onto that axis's plane, in a 3 x 2 grid; a
/// vertex on a border has one UV per chart.
void cube_atlas(Mesh& m) {
  m.uvs.clear();
  m.uv_faces.clear();
  std::map<std::pair<std::uint32_t, int>, std::uint32_t> index;
  for (const Tri& t : m.faces) {
    const Vec3 c = m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]];
    int axis = 0;
    c.cwiseAbs().maxCoeff(&axis);
    const int chart = 2 * axis + (c[axis] < 0 ? 1 : 0);
    Tri u{};
    for (int k = 0; k < 3; ++k) {
      const auto key = std::make_pair(t[static_cast<std::size_t>(k)], chart);
      auto it = index.find(key);
      if (it == index.end()) {
        const Vec3& p = m.positions[key.first];
        const double a = p[(axis + 1) % 3], b = p[(axis + 2) % 3];  // in [-1, 1]
        const double u0 = (chart % 3) / 3.0, v0 = (chart / 3) / 2.0;
        it = index.emplace(key, static_cast<std::uint32_t>(m.uvs.size())).first;
        m.uvs.emplace_back(u0 + (0.5 + 0.45 * a) / 3.0, v0 + (0.5 + 0.45 * b) / 2.0);
      }
      u[static_cast<std::size_t>(k)] = it->second;
    }
    m.uv_faces.push_back(u);
  }
}

/// The frame's texture painted from the field through each face's UV map: the
/// texels inside each face, then (for bilinear reads across chart borders) the
/// unpainted texels within 3 of a face's UV box, by that face's map extended.
Image paint_any(const Mesh& m, int size) {
  Image im(size, size);
  std::vector<std::uint8_t> painted(static_cast<std::size_t>(size) * size, 0);
  for (const bool inside_only : {true, false}) {
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const auto [x0, y0, x1, y1] = texel_box(m, f, size);
      for (int y = std::max(0, static_cast<int>(y0) - 3); y <= std::min(size - 1, static_cast<int>(y1) + 3);
           ++y) {
        for (int x = std::max(0, static_cast<int>(x0) - 3); x <= std::min(size - 1, static_cast<int>(x1) + 3);
             ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * size + x;
          if (painted[i]) continue;
          Vec3 p;
          if (!texel_point(m, f, size, x, y, p) && inside_only) continue;
          painted[i] = 1;
          im.set(x, y, to_rgb(field(p)));
        }
      }
    }
  }
  return im;
}

struct Scene {
  Mesh frame, key;
  Image texture;
  int size = 512;
  Scene() {
    frame = test::icosphere(2);  // 320 faces, radius 1
    key = frame;
    const int cell = atlas(frame, size, false, false);
    atlas(key, size, true, true);  // another layout: faces in reverse order, every chart mirrored
    texture = paint(frame, size, cell);
  }
};

/// PSNR (dB, peak 255) of `im` against the field over the key's covered texels
/// (at the key's points, or with `onto` at their nearest points on it).
double psnr_against_field(const Mesh& key, const Image& im, int size, std::size_t& count,
                          const TriangleBvh* onto = nullptr) {
  double se = 0.0;
  count = 0;
  for (std::size_t f = 0; f < key.faces.size(); ++f) {
    const auto [x0, y0, x1, y1] = texel_box(key, f, size);
    for (int y = static_cast<int>(y0); y <= static_cast<int>(y1) && y < size; ++y) {
      for (int x = static_cast<int>(x0); x <= static_cast<int>(x1) && x < size; ++x) {
        Vec3 p;
        if (!texel_point(key, f, size, x, y, p)) continue;
        if (onto) p = onto->closest(p).point;
        const Rgb c = im.at(x, y);
        const Vec3 d = Vec3(c[0], c[1], c[2]) - field(p);
        se += d.squaredNorm() / 3.0;
        ++count;
      }
    }
  }
  return 10.0 * std::log10(255.0 * 255.0 / (se / static_cast<double>(count)));
}

TEST(Bake, CarriesTheFramesTextureOntoAnotherLayoutExactly) {
  // The same surface under two atlases (the key's: other cells, mirrored
  // charts): the baked texture must show the field where the key's charts are.
  const Scene s;
  const KeyAtlas atlas(s.key, s.size, s.size);
  const TriangleBvh bvh(s.frame);
  BakeReport report;
  const Image baked = atlas.bake(s.key.positions, s.frame, bvh, s.texture, nullptr, &report);
  EXPECT_EQ(report.covered, atlas.covered_texels());
  EXPECT_EQ(report.kept, 0u);
  EXPECT_EQ(report.transferred, report.covered);
  std::size_t count = 0;
  const double psnr = psnr_against_field(s.key, baked, s.size, count);
  EXPECT_NEAR(static_cast<double>(count), static_cast<double>(report.covered),
              0.02 * static_cast<double>(report.covered));  // texel centres on the charts' edges
  EXPECT_GT(psnr, 40.0);  // the target before video coding; measured 58.8 dB
}

TEST(Bake, TheWalkFindsWhatTheTreeFindsOnAnotherTriangulation) {
  // The frame: a finer sphere (1280 faces) with a cube-map atlas of six
  // charts; the key: the coarser one (320 faces) under the mirrored layout of
  // one chart per face. Each key texel's truth is the field at its nearest
  // point on the frame.
  Mesh frame = test::icosphere(3), key = test::icosphere(2);
  const int size = 1024;
  cube_atlas(frame);
  const Image texture = paint_any(frame, size);
  atlas(key, size, true, true);
  const TriangleBvh bvh(frame);
  double psnr[2];
  Image baked[2];
  BakeReport report[2];
  for (const bool exact : {false, true}) {
    BakeOptions o;
    o.exact = exact;
    const KeyAtlas a(key, size, size, o);
    baked[exact] = a.bake(key.positions, frame, bvh, texture, nullptr, &report[exact]);
    EXPECT_EQ(report[exact].kept, 0u);
    std::size_t count = 0;
    psnr[exact] = psnr_against_field(key, baked[exact], size, count, &bvh);
  }
  EXPECT_EQ(report[1].searched, report[1].covered);
  // On a convex surface the walk's local minimum is the nearest point: no texel needs the tree.
  EXPECT_EQ(report[0].searched, 0u);
  EXPECT_GT(psnr[1], 40.0);
  // The same points up to rounding at the frame's edges (either face's UV there).
  std::size_t differ = 0;
  for (std::size_t i = 0; i < baked[0].rgb.size(); ++i)
    differ += std::abs(int{baked[0].rgb[i]} - int{baked[1].rgb[i]}) > 1;
  EXPECT_LT(differ, baked[0].rgb.size() / 10000) << "walk " << psnr[0] << " dB, tree " << psnr[1] << " dB";
  EXPECT_NEAR(psnr[0], psnr[1], 0.05);
}

TEST(Bake, TexelsTheFrameDoesNotShowKeepThePreviousColour) {
  const Scene s;
  const KeyAtlas atlas(s.key, s.size, s.size);
  const TriangleBvh bvh(s.frame);
  Image previous(s.size, s.size);
  for (std::size_t i = 0; i < previous.rgb.size(); ++i)
    previous.rgb[i] = static_cast<std::uint8_t>(i * 13 % 256);
  // Far away (the key moved by 3, clear of the frame; the limit is 1 % of its diagonal): every texel keeps
  // its colour.
  std::vector<Vec3> moved = s.key.positions;
  for (Vec3& p : moved) p.x() += 3.0;
  BakeReport report;
  Image baked = atlas.bake(moved, s.frame, bvh, s.texture, &previous, &report);
  EXPECT_EQ(report.kept, report.covered);
  Image expected = previous;
  atlas.fill_gutter(expected);
  EXPECT_EQ(baked.rgb, expected.rgb);
  // Turned away (every key face reversed, on the frame's surface): kept too.
  Mesh inside = s.key;
  for (Tri& t : inside.faces) std::swap(t[1], t[2]);
  for (Tri& t : inside.uv_faces) std::swap(t[1], t[2]);
  const KeyAtlas reversed(inside, s.size, s.size);
  baked = reversed.bake(inside.positions, s.frame, bvh, s.texture, &previous, &report);
  EXPECT_EQ(report.kept, report.covered);
  // With a wider angle allowed the same texels are transferred.
  BakeOptions o;
  o.max_normal_angle = 180.0;
  const KeyAtlas any(inside, s.size, s.size, o);
  (void)any.bake(inside.positions, s.frame, bvh, s.texture, &previous, &report);
  EXPECT_EQ(report.kept, 0u);
}

TEST(Bake, TheGutterIsTheMeanOfTheChartTexelsBesideIt) {
  const Scene s;
  BakeOptions o;
  o.gutter = 8;
  const KeyAtlas atlas(s.key, s.size, s.size, o);
  const TriangleBvh bvh(s.frame);
  BakeReport report;
  const Image baked = atlas.bake(s.key.positions, s.frame, bvh, s.texture, nullptr, &report);
  EXPECT_GT(report.gutter, 0u);
  // Every texel beside a chart but outside every chart shows the mean of its chart neighbours' colours.
  const KeyAtlas none(s.key, s.size, s.size, BakeOptions{0, 0, 0});
  Image charts = none.bake(s.key.positions, s.frame, bvh, s.texture);
  std::size_t checked = 0, matched = 0;
  for (int y = 1; y + 1 < s.size; ++y) {
    for (int x = 1; x + 1 < s.size; ++x) {
      if (charts.at(x, y) != Rgb{0, 0, 0}) continue;  // a chart texel (the field is never black)
      int sum[3] = {0, 0, 0}, count = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Rgb n = charts.at(x + dx, y + dy);
          if (n == Rgb{0, 0, 0}) continue;
          for (int c = 0; c < 3; ++c) sum[c] += n[static_cast<std::size_t>(c)];
          ++count;
        }
      if (count == 0) continue;
      ++checked;
      bool same = true;
      for (int c = 0; c < 3; ++c)
        same = same && baked.at(x, y)[static_cast<std::size_t>(c)] == (sum[c] + count / 2) / count;
      matched += same;
    }
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_EQ(matched, checked);
  // Beyond 8 rings nothing is filled: the far corner of the last, empty cells stays black.
  EXPECT_EQ(baked.at(s.size - 1, s.size - 1), (Rgb{0, 0, 0}));
}

TEST(Bake, BadInputIsRefused) {
  const Scene s;
  Mesh bare = s.key;
  bare.uvs.clear();
  bare.uv_faces.clear();
  EXPECT_THROW(KeyAtlas(bare, 64, 64), MeshError);
  EXPECT_THROW(KeyAtlas(s.key, 0, 64), MeshError);
  const KeyAtlas atlas(s.key, 64, 64);
  const TriangleBvh bvh(s.frame);
  std::vector<Vec3> few(s.key.positions.begin(), s.key.positions.begin() + 10);
  EXPECT_THROW((void)atlas.bake(few, s.frame, bvh, s.texture), MeshError);
  const Image wrong(32, 32);
  EXPECT_THROW((void)atlas.bake(s.key.positions, s.frame, bvh, s.texture, &wrong), MeshError);
  EXPECT_THROW((void)atlas.bake(s.key.positions, s.frame, bvh, Image()), MeshError);
  EXPECT_THROW((void)atlas.bake(s.key.positions, bare, bvh, s.texture), MeshError);
  // A group baker handed a tree of another mesh, or a frame before any key.
  GroupBaker baker;
  EXPECT_THROW((void)baker.frame(s.key.positions, s.frame, s.texture), MeshError);
  (void)baker.key(s.key, s.texture);
  const TriangleBvh other(test::icosphere(1));
  ASSERT_NE(test::icosphere(1).faces.size(), s.frame.faces.size());
  EXPECT_THROW((void)baker.frame(s.key.positions, s.frame, s.texture, nullptr, &other), MeshError);
  // With the frame's own tree, the same picture as with the one it builds.
  const Image own = baker.frame(s.key.positions, s.frame, s.texture);
  (void)baker.key(s.key, s.texture);
  EXPECT_EQ(baker.frame(s.key.positions, s.frame, s.texture, nullptr, &bvh).rgb, own.rgb);
}

}  // namespace
}  // namespace tempomesh
