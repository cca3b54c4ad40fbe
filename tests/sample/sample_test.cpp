#include "tempomesh/sample/sample.h"
#include "support/shapes.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <random>

namespace tempomesh {
namespace {

Vec3 bounding_box_of(const std::vector<Vec3>& points) {
  Vec3 lo = points.front(), hi = points.front();
  for (const Vec3& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return hi - lo;
}

SampleOptions small_options() {
  SampleOptions o;
  o.frames = 4;
  o.target_faces = 20000;
  o.texture_size = 64;
  return o;
}

TEST(Sample, FramesAreClosedManifoldSurfacesNearTheTargetSize) {
  const SampleFigure fig(small_options());
  for (std::size_t i = 0; i < 3; ++i) {
    const SampleFrame f = fig.frame(i);
    EXPECT_NO_THROW(validate(f.mesh, "sample"));
    const TopologyReport t = analyze_topology(f.mesh);
    EXPECT_TRUE(t.closed()) << "frame " << i;
    EXPECT_TRUE(t.manifold()) << "frame " << i;
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler_characteristic, 2);  // a sphere-like figure
    EXPECT_NEAR(static_cast<double>(f.mesh.faces.size()), 20000.0, 0.25 * 20000.0);
    EXPECT_EQ(f.rest.size(), f.mesh.positions.size());
    ASSERT_TRUE(f.mesh.has_uvs());
    EXPECT_GT(t.uv_charts, 10u);
    for (const Vec2& uv : f.mesh.uvs) {
      EXPECT_GE(uv.minCoeff(), 0.0);
      EXPECT_LE(uv.maxCoeff(), 1.0);
    }
  }
}

TEST(Sample, StaysOneSphereAndItsTrianglesFollowItsPose) {
  // Over the walk cycle (four frames): no frame bridges the gap between an arm and the body (a bridge is a
  // handle: the Euler characteristic falls below 2), and every edge the posing stretched was
  // halved until it is no longer than the grid's spacing, so that a face's middle, mapped to
  // the rest surface and posed, lies near the face.
  SampleOptions o = small_options();
  o.frames = 60;
  const SampleFigure fig(o);
  const double h = fig.grid_spacing();
  double worst_middle = 0.0;
  for (std::size_t i : {0u, 17u, 34u, 51u}) {
    const SampleFrame f = fig.frame(i);
    EXPECT_EQ(analyze_topology(f.mesh).euler_characteristic, 2) << "frame " << i;
    std::size_t long_edges = 0;
    for (const Tri& t : f.mesh.faces) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
        const double posed = (f.mesh.positions[a] - f.mesh.positions[b]).norm();
        long_edges += posed > h && posed > 1.2 * (f.rest[a] - f.rest[b]).norm() + 1e-9;
      }
      const Vec3 middle = (f.mesh.positions[t[0]] + f.mesh.positions[t[1]] + f.mesh.positions[t[2]]) / 3.0;
      const Vec3 rest = (f.rest[t[0]] + f.rest[t[1]] + f.rest[t[2]]) / 3.0;
      worst_middle = std::max(worst_middle, (fig.pose(rest, i) - middle).norm());
    }
    EXPECT_EQ(long_edges, 0u) << "frame " << i;
  }
  std::printf("faces' middles posed from rest: at most %.2f mm from the posed face (grid %.1f mm)\n",
              worst_middle, h);
  EXPECT_LT(worst_middle, 0.3 * h);  // (15.4 mm before issue 40 split the stretched edges)
}

TEST(Sample, CoarseFramesAreAFineFigureRemeshed) {
  // Under 20 000 faces the figure is polygonized at 20 000 and remeshed down: the same grid,
  // the target's faces, every vertex still its rest point posed, still one sphere.
  SampleOptions o = small_options();
  o.target_faces = 3000;
  const SampleFigure coarse(o), fine(small_options());
  EXPECT_EQ(coarse.grid_spacing(), fine.grid_spacing());
  const SampleFrame f = coarse.frame(2);
  EXPECT_NEAR(static_cast<double>(f.mesh.faces.size()), 3000.0, 0.1 * 3000.0);
  const TopologyReport t = analyze_topology(f.mesh);
  EXPECT_TRUE(t.closed() && t.manifold());
  EXPECT_EQ(t.euler_characteristic, 2);
  ASSERT_EQ(f.rest.size(), f.mesh.positions.size());
  double off = 0.0, at_rest = 0.0;
  for (std::size_t v = 0; v < f.rest.size(); ++v) {
    off = std::max(off, (coarse.pose(f.rest[v], 2) - f.mesh.positions[v]).norm());
    at_rest = std::max(at_rest, std::abs(SampleFigure::rest_distance(f.rest[v])));
  }
  EXPECT_LT(off, 1e-9);
  EXPECT_LT(at_rest, 0.05);  // mm: on the rest surface
  ASSERT_TRUE(f.mesh.has_uvs());
  EXPECT_EQ(f.mesh.uv_faces.size(), f.mesh.faces.size());
}

TEST(Sample, EveryFrameIsTriangulatedAnew) {
  const SampleFigure fig(small_options());
  const SampleFrame a = fig.frame(0), b = fig.frame(1);
  // The grid moves: no vertex of frame 1 coincides with one of frame 0.
  std::size_t same = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(200, b.mesh.positions.size()); ++i)
    for (const Vec3& p : a.mesh.positions) same += (p - b.mesh.positions[i]).norm() < 1e-9;
  EXPECT_EQ(same, 0u);
}

TEST(Sample, IsDeterministic) {
  const SampleFigure f1(small_options()), f2(small_options());
  const SampleFrame a = f1.frame(2), b = f2.frame(2);
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.faces, b.mesh.faces);
  EXPECT_EQ(a.rest, b.rest);
}

TEST(Sample, FiguresMove) {
  const SampleFigure fig(small_options());
  const SampleFrame a = fig.frame(0), b = fig.frame(3);
  // The hands and feet travel: bounding boxes differ by more than the grid spacing.
  const Vec3 d = (bounding_box_of(a.mesh.positions) - bounding_box_of(b.mesh.positions)).cwiseAbs();
  EXPECT_GT(d.maxCoeff(), fig.grid_spacing());
}

TEST(Sample, GroundTruthRestPointsLieOnTheRestSurface) {
  const SampleFigure fig(small_options());
  const double h = fig.grid_spacing();
  for (std::size_t i : {1u, 3u}) {
    const SampleFrame f = fig.frame(i);
    double worst = 0.0, sum = 0.0;
    for (const Vec3& r : f.rest) {
      const double d = std::abs(SampleFigure::rest_distance(r));
      worst = std::max(worst, d);
      sum += d;
    }
    // Vertices are interpolated on grid edges: off the exact surface by a
    // small fraction of the grid spacing only.
    EXPECT_LT(sum / static_cast<double>(f.rest.size()), 0.04 * h) << "frame " << i;
    EXPECT_LT(worst, 0.4 * h) << "frame " << i;
  }
}

TEST(Sample, GroundTruthMapsPointsBetweenFrames) {
  const SampleFigure fig(small_options());
  const SampleFrame a = fig.frame(0), b = fig.frame(3);
  // Posing frame 0's rest points gives frame 0's vertices exactly.
  for (std::size_t v = 0; v < a.rest.size(); v += 97)
    EXPECT_LT((fig.pose(a.rest[v], 0) - a.mesh.positions[v]).norm(), 1e-9);
  // Frame 0's points posed at frame 3 lie on frame 3's surface (which is
  // triangulated differently), while their frame-0 positions do not.
  double on = 0.0, off = 0.0;
  int n = 0;
  for (std::size_t v = 0; v < a.rest.size(); v += 211, ++n) {
    on += test::point_mesh_distance(fig.pose(a.rest[v], 3), b.mesh);
    off += test::point_mesh_distance(a.mesh.positions[v], b.mesh);
  }
  EXPECT_LT(on / n, 0.05 * fig.grid_spacing());
  EXPECT_GT(off / n, 0.5 * fig.grid_spacing());
}

TEST(Sample, WritesFramesGroundTruthAndTexture) {
  test::TempDir dir;
  std::size_t calls = 0;
  const SampleWriteResult r = write_sample(dir.path(), small_options(), [&](std::size_t) { ++calls; });
  EXPECT_EQ(r.frames, 4u);
  EXPECT_EQ(calls, 4u);
  EXPECT_TRUE(std::filesystem::exists(dir / "frames/texture.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "sample.json"));
  const Sequence frames = Sequence::open((dir.path() / "frames").string());
  const Sequence truth = Sequence::open((dir.path() / "rest/%05d.ply").string());
  ASSERT_EQ(frames.size(), 4u);
  ASSERT_EQ(truth.size(), 4u);
  const Mesh m = frames.load(2), g = truth.load(2);
  EXPECT_EQ(m.faces, g.faces);
  EXPECT_EQ(m.positions.size(), g.positions.size());
  EXPECT_TRUE(m.has_uvs());
  EXPECT_EQ(std::filesystem::path(m.texture_path).filename(), "texture.png");
  // Written frames equal generated ones (exact round trip).
  const SampleFrame f = SampleFigure(small_options()).frame(2);
  EXPECT_EQ(m.positions, f.mesh.positions);
  for (std::size_t v = 0; v < f.rest.size(); ++v) EXPECT_LT((g.positions[v] - f.rest[v]).norm(), 1e-3);
}

TEST(Sample, FrameTexturesGiveEveryFrameItsOwnLayoutAndImage) {
  SampleOptions o = small_options();
  o.frame_textures = true;
  o.texture_size = 512;
  test::TempDir dir;
  write_sample(dir.path(), o);
  EXPECT_FALSE(std::filesystem::exists(dir / "frames/texture.png"));
  const Sequence frames = Sequence::open((dir.path() / "frames").string());
  ASSERT_EQ(frames.size(), 4u);
  const Mesh m0 = frames.load(0), m1 = frames.load(1);
  EXPECT_EQ(std::filesystem::path(m1.texture_path).filename(), "00001.png");
  EXPECT_TRUE(std::filesystem::exists(m1.texture_path));
  // The same rest point lands in another place of each frame's atlas: the
  // charts' UV bounding boxes move between frames.
  auto uv_box = [](const Mesh& m) {
    Vec2 lo(1, 1), hi(0, 0);
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      if (m.positions[m.faces[f][0]].y() > 1500)  // faces of the head
        for (const std::uint32_t t : m.uv_faces[f]) {
          lo = lo.cwiseMin(m.uvs[t]);
          hi = hi.cwiseMax(m.uvs[t]);
        }
    return std::pair{lo, hi};
  };
  EXPECT_GT((uv_box(m0).first - uv_box(m1).first).norm(), 0.1);
  // The painted colour is the field at the rest point: a texel at a vertex's
  // UV shows the field there, times the frame's brightness.
  const SampleFigure fig(o);
  const SampleFrame f = fig.frame(1);
  const Image painted = paint_frame_texture(f, o.texture_size, sample_brightness(1, o.fps));
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < f.mesh.faces.size(); k += 7) {
    const Tri& t = f.mesh.uv_faces[k];
    const Tri& v = f.mesh.faces[k];
    const Vec2 uv = (f.mesh.uvs[t[0]] + f.mesh.uvs[t[1]] + f.mesh.uvs[t[2]]) / 3.0;
    const Vec3 rest = (f.rest[v[0]] + f.rest[v[1]] + f.rest[v[2]]) / 3.0;
    const Vec3 d = sample_bilinear(painted, uv) - sample_brightness(1, o.fps) * sample_colour(rest);
    sum += d.cwiseAbs().mean();
    ++n;
  }
  // Bilinear between texels of neighbouring faces (and gutter at seams): the
  // field's slope over a texel. Measured 0.7 levels at 512 texels (the planar
  // charts use 12 % of the atlas).
  std::printf("mean error at face centres: %.2f levels\n", sum / static_cast<double>(n));
  EXPECT_LT(sum / static_cast<double>(n), 1.5);
  EXPECT_NE(sample_brightness(0, 30.0), sample_brightness(15, 30.0));
}

TEST(Sample, FrameLayoutChartsDoNotOverlap) {
  // A capture's atlas gives every surface point its own texels; a chart that
  // folds (or two parts projected onto one place) makes re-baking ambiguous.
  SampleOptions o = small_options();
  o.frame_textures = true;
  const SampleFigure fig(o);
  for (const std::size_t i : {0u, 3u}) {
    const Mesh& m = fig.frame(i).mesh;
    const int n = 1024;
    std::vector<std::uint8_t> cover(static_cast<std::size_t>(n) * n, 0);
    std::size_t covered = 0, twice = 0;
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      Vec2 p[3];
      for (int k = 0; k < 3; ++k) {
        const Vec2& uv = m.uvs[m.uv_faces[f][static_cast<std::size_t>(k)]];
        p[k] = Vec2(uv.x() * n, (1.0 - uv.y()) * n);
      }
      const double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
      ASSERT_GT(std::abs(area), 1e-9) << "face " << f << " has no area in the atlas";
      const int x0 = std::max(0, static_cast<int>(std::min({p[0].x(), p[1].x(), p[2].x()}))),
                x1 = std::min(n - 1, static_cast<int>(std::max({p[0].x(), p[1].x(), p[2].x()})) + 1),
                y0 = std::max(0, static_cast<int>(std::min({p[0].y(), p[1].y(), p[2].y()}))),
                y1 = std::min(n - 1, static_cast<int>(std::max({p[0].y(), p[1].y(), p[2].y()})) + 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const Vec2 q(x + 0.5, y + 0.5);
          auto edge = [&](const Vec2& a, const Vec2& b) {
            return ((b - a).x() * (q - a).y() - (b - a).y() * (q - a).x()) / area;
          };
          if (edge(p[1], p[2]) <= 0 || edge(p[2], p[0]) <= 0 || edge(p[0], p[1]) <= 0) continue;
          std::uint8_t& c = cover[static_cast<std::size_t>(y) * n + static_cast<std::size_t>(x)];
          covered += c == 0;
          twice += c == 1;
          c = static_cast<std::uint8_t>(std::min(c + 1, 2));
        }
    }
    EXPECT_GT(covered, 50000u);
    // Measured 0 to 1 texel; the earlier cylindrical charts: 0.4 % of the texels.
    EXPECT_LT(static_cast<double>(twice), 1e-4 * static_cast<double>(covered)) << "frame " << i;
  }
}

}  // namespace
}  // namespace tempomesh
