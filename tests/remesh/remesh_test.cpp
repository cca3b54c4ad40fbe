#include "tempomesh/remesh/remesh.h"
#include "support/data.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/sampling.h"

#include <gtest/gtest.h>

#include <map>
#include <tuple>

namespace tempomesh {
namespace {

/// UV of the point of `m` nearest to p (interpolated in the nearest face).
Vec2 uv_at(const Mesh& m, const TriangleBvh& bvh, const Vec3& p) {
  const ClosestPoint c = bvh.closest(p);
  const Tri& t = m.uv_faces[c.face];
  return c.barycentric[0] * m.uvs[t[0]] + c.barycentric[1] * m.uvs[t[1]] + c.barycentric[2] * m.uvs[t[2]];
}

/// A sphere with a longitude/latitude UV map: a seam along one meridian, poles as chart corners.
Mesh uv_sphere() {
  Mesh m = test::icosphere(4, 1.0);
  m.uv_faces.clear();
  std::map<std::pair<std::uint32_t, int>, std::uint32_t> index;
  for (const Tri& t : m.faces) {
    double u[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.positions[t[k]];
      u[k] = std::atan2(p.y(), p.x()) / (2 * M_PI) + 0.5;
    }
    const bool wraps = *std::max_element(u, u + 3) - *std::min_element(u, u + 3) > 0.5;
    Tri uvt;
    for (int k = 0; k < 3; ++k) {
      const int wrap = wraps && u[k] < 0.5 ? 1 : 0;
      const auto [it, inserted] =
          index.emplace(std::pair{t[k], wrap}, static_cast<std::uint32_t>(m.uvs.size()));
      if (inserted) {
        const Vec3& p = m.positions[t[k]];
        m.uvs.emplace_back(0.8 * (u[k] + wrap), std::acos(std::clamp(p.z(), -1.0, 1.0)) / M_PI);
      }
      uvt[k] = it->second;
    }
    m.uv_faces.push_back(uvt);
  }
  return m;
}

TEST(Remesh, HalvesASphereIntoWellShapedTriangles) {
  Mesh in = test::icosphere(4, 1.0);
  // Make the input irregular: squash it into an ellipsoid and jitter along the surface.
  for (Vec3& p : in.positions) p.z() *= 0.7;
  RemeshOptions o;
  o.target_ratio = 0.5;
  o.keep_uv_seams = false;
  const RemeshResult r = remesh(in, o);
  validate(r.mesh, "remeshed");
  const TopologyReport t = analyze_topology(r.mesh);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.manifold());
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.euler_characteristic, 2);
  const double n_in = static_cast<double>(in.positions.size());
  EXPECT_NEAR(static_cast<double>(r.mesh.positions.size()), 0.5 * n_in, 0.2 * n_in);
  EXPECT_GT(r.report.fraction_min_angle_ok, 0.9);
  EXPECT_LT(r.report.edge_stddev / r.report.edge_mean, 0.3);
  // Close to the input, and no face turned over.
  CompareOptions co;
  co.sampling.count = 50000;
  const Comparison c = compare(in, r.mesh, co);
  EXPECT_LT(c.surface->hausdorff(), 0.01 * c.ref_diagonal);
  const TriangleBvh bvh(in);
  const auto in_n = face_normals(in);
  const auto out_n = face_normals(r.mesh);
  for (std::size_t f = 0; f < r.mesh.faces.size(); ++f) {
    const Tri& tri = r.mesh.faces[f];
    const Vec3 centroid =
        (r.mesh.positions[tri[0]] + r.mesh.positions[tri[1]] + r.mesh.positions[tri[2]]) / 3.0;
    EXPECT_GT(out_n[f].dot(in_n[bvh.closest(centroid).face]), 0.5) << "face " << f;
  }
}

TEST(Remesh, TargetsAreHonoured) {
  const Mesh in = test::icosphere(4, 1.0);
  RemeshOptions o;
  // The edge length is steered during the first rounds: the count lands within a few percent.
  for (std::size_t n : {300u, 600u, 1200u}) {
    o.target_vertices = n;
    const RemeshResult r = remesh(in, o);
    EXPECT_NEAR(static_cast<double>(r.mesh.positions.size()), static_cast<double>(n),
                0.08 * static_cast<double>(n));
  }
  o = RemeshOptions{};
  o.target_edge = 0.2;
  const RemeshResult r = remesh(in, o);
  EXPECT_NEAR(r.report.edge_mean, 0.2, 0.04);
  EXPECT_DOUBLE_EQ(r.report.target_edge, 0.2);
}

TEST(Remesh, KeepsBoundaries) {
  Mesh in = test::grid(30);  // open square, boundary of 120 edges, per-vertex UVs
  for (Vec3& p : in.positions) p.z() = 0.1 * std::sin(3 * p.x()) * std::cos(2 * p.y());
  RemeshOptions o;
  o.target_ratio = 0.5;
  const RemeshResult r = remesh(in, o);
  const TopologyReport t = analyze_topology(r.mesh);
  EXPECT_TRUE(t.manifold());
  EXPECT_EQ(t.components, 1u);
  EXPECT_GT(t.boundary_edges, 0u);
  // Every boundary vertex of the output lies on the input's square outline, and
  // the four corners are still there.
  std::vector<int> count(r.mesh.positions.size(), 0);
  for (const Edge& e : unique_edges(r.mesh)) {
    if (e.face_count != 1) continue;
    ++count[e.v0];
    ++count[e.v1];
  }
  std::size_t corners = 0;
  for (std::size_t v = 0; v < count.size(); ++v) {
    if (!count[v]) continue;
    const Vec3& p = r.mesh.positions[v];
    const double to_outline = std::min({p.x(), 1 - p.x(), p.y(), 1 - p.y()});
    EXPECT_LT(std::abs(to_outline), 1e-12) << p.transpose();
    corners += (p.x() == 0 || p.x() == 1) && (p.y() == 0 || p.y() == 1);
  }
  EXPECT_EQ(corners, 4u);
}

TEST(Remesh, UvSeamsAreKeptAndUvsMatchTheInput) {
  const Mesh in = uv_sphere();
  const TopologyReport ti = analyze_topology(in);
  ASSERT_GT(ti.uv_seam_edges, 0u);
  RemeshOptions o;
  o.target_ratio = 0.5;
  const RemeshResult r = remesh(in, o);
  validate(r.mesh, "remeshed");
  const TopologyReport t = analyze_topology(r.mesh);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.uv_charts, ti.uv_charts);
  // UVs at random surface points of the output match the input's at the nearest point.
  const TriangleBvh in_bvh(in), out_bvh(r.mesh);
  SamplingOptions so;
  so.count = 3000;
  const SurfaceSamples s = sample_surface(r.mesh, so);
  // The input's seam edges: across them the UV map jumps, so points right next
  // to a seam are left out, and so are the poles, where the map is singular.
  std::vector<std::pair<Vec3, Vec3>> seam;
  {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<std::uint32_t, std::uint32_t>>
        first;  // edge -> uv pair
    for (std::size_t f = 0; f < in.faces.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = in.faces[f][k], b = in.faces[f][(k + 1) % 3];
        const std::uint32_t ua = in.uv_faces[f][k], ub = in.uv_faces[f][(k + 1) % 3];
        const auto key = std::minmax(a, b);
        const auto uv = a < b ? std::pair{ua, ub} : std::pair{ub, ua};
        const auto [it, inserted] = first.emplace(key, uv);
        if (!inserted && it->second != uv) seam.emplace_back(in.positions[a], in.positions[b]);
      }
  }
  ASSERT_FALSE(seam.empty());
  auto near_seam = [&](const Vec3& p) {
    for (const auto& [a, b] : seam) {
      const double u = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      if ((p - (a + u * (b - a))).norm() < 0.03) return true;
    }
    return false;
  };
  double worst = 0.0;
  Vec3 worst_at = Vec3::Zero();
  std::size_t checked = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (std::abs(s.points[i].z()) > 0.95 || near_seam(s.points[i])) continue;
    ++checked;
    const Tri& ut = r.mesh.uv_faces[s.faces[i]];
    const Tri& pt = r.mesh.faces[s.faces[i]];
    // Barycentrics of the sample in its own output face.
    const Vec3 bary = closest_point_on_triangle(s.points[i], r.mesh.positions[pt[0]], r.mesh.positions[pt[1]],
                                                r.mesh.positions[pt[2]]);
    const Vec2 ours = bary[0] * r.mesh.uvs[ut[0]] + bary[1] * r.mesh.uvs[ut[1]] + bary[2] * r.mesh.uvs[ut[2]];
    const Vec2 theirs = uv_at(in, in_bvh, s.points[i]);
    if ((ours - theirs).norm() > worst) {
      worst = (ours - theirs).norm();
      worst_at = s.points[i];
    }
  }
  // Output triangles are flat where the input was curved: allow a few hundredths of the atlas.
  EXPECT_GT(checked, s.points.size() / 2);
  EXPECT_LT(worst, 0.03) << "at " << worst_at.transpose();
  (void)out_bvh;
}

TEST(Remesh, KeepsSharpEdgesAndCorners) {
  // A cube of 12 x 12 squares per side: its 12 edges are 90-degree creases, its 8 corners tips.
  const Mesh cube = test::box(1, 1, 1, 1.0 / 12);
  ASSERT_TRUE(analyze_topology(cube).closed());
  RemeshOptions o;
  o.target_ratio = 0.4;
  const RemeshResult r = remesh(cube, o);
  const TopologyReport t = analyze_topology(r.mesh);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.manifold());
  EXPECT_GT(r.report.feature_edges, 0u);
  // Every output vertex stays on the cube, the corners are all still there, and
  // no face leans across an edge: each lies in one side's plane.
  std::size_t corners = 0;
  for (const Vec3& p : r.mesh.positions) {
    int on_faces = 0;
    for (int k = 0; k < 3; ++k) on_faces += std::abs(p[k]) < 1e-9 || std::abs(p[k] - 1) < 1e-9;
    EXPECT_GE(on_faces, 1) << p.transpose();
    corners += on_faces == 3;
  }
  EXPECT_EQ(corners, 8u);
  for (const Tri& f : r.mesh.faces) {
    bool planar = false;
    for (int k = 0; k < 3; ++k) {
      const double c = r.mesh.positions[f[0]][k];
      planar = planar || ((std::abs(c) < 1e-9 || std::abs(c - 1) < 1e-9) &&
                          std::abs(r.mesh.positions[f[1]][k] - c) < 1e-9 &&
                          std::abs(r.mesh.positions[f[2]][k] - c) < 1e-9);
    }
    EXPECT_TRUE(planar);
  }
  CompareOptions co;
  co.sampling.count = 20000;
  EXPECT_LT(compare(cube, r.mesh, co).surface->hausdorff(), 1e-9);
}

TEST(Remesh, KeepsComponentsApartAndWorksAroundDegenerateFaces) {
  // Two spheres (two components); one has duplicate points joined by zero-area
  // faces, as captures have: a vertex split into two coincident copies.
  Mesh a = test::icosphere(3, 1.0);
  const Mesh b = test::icosphere(3, 1.0);
  const auto off = static_cast<std::uint32_t>(a.positions.size());
  for (const Vec3& p : b.positions) a.positions.push_back(p + Vec3(3, 0, 0));
  for (Tri t : b.faces) a.faces.push_back({t[0] + off, t[1] + off, t[2] + off});
  {
    // Face (u, w, x) becomes (u', w, x), u' a copy of u at the same point, and two
    // zero-area faces (u, w, u') and (u, u', x) close the surface again.
    const Tri t0 = a.faces[0];
    const auto copy = static_cast<std::uint32_t>(a.positions.size());
    a.positions.push_back(a.positions[t0[0]]);
    a.faces[0] = {copy, t0[1], t0[2]};
    a.faces.push_back({t0[0], t0[1], copy});  // zero area: u and its copy coincide
    a.faces.push_back({t0[0], copy, t0[2]});
  }
  const TopologyReport ti = analyze_topology(a);
  ASSERT_GT(ti.degenerate_faces, 0u);
  ASSERT_TRUE(ti.closed());
  const RemeshResult r = remesh(a, RemeshOptions{});
  const TopologyReport t = analyze_topology(r.mesh);
  EXPECT_EQ(t.components, 2u);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.manifold());
  EXPECT_EQ(t.degenerate_faces, 0u);
  for (const Vec3& p : r.mesh.positions) EXPECT_TRUE(p.allFinite());
  EXPECT_GT(r.report.fraction_min_angle_ok, 0.98);
}

TEST(Remesh, DropsComponentsWithoutArea) {
  // A sphere and, beside it, capture debris: a loose triangle whose corners lie on
  // one line and a sliver a few hundredths of the sphere's size.
  Mesh a = test::icosphere(3, 1.0);
  for (int i = 0; i < 2; ++i) {
    const auto v = static_cast<std::uint32_t>(a.positions.size());
    for (int c = 0; c < 3; ++c) a.positions.emplace_back(2.0 + 0.01 * c, 0.5 * i, c == 1 ? 0.002 * i : 0.0);
    a.faces.push_back({v, v + 1, v + 2});
  }
  const RemeshResult r = remesh(a, RemeshOptions{});
  const TopologyReport t = analyze_topology(r.mesh);
  EXPECT_EQ(t.components, 1u);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(r.report.small_component_faces_dropped, 2u);
  for (const Vec3& p : r.mesh.positions) EXPECT_LT(p.norm(), 1.01);  // nothing left of the debris
  // A mesh made of debris alone is an error, not an empty result.
  Mesh debris;
  debris.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  debris.faces = {{0, 1, 2}};
  EXPECT_THROW(remesh(debris, RemeshOptions{}), MeshError);
  RemeshOptions fixed;
  fixed.target_edge = 0.5;
  EXPECT_THROW(remesh(debris, fixed), MeshError);
}

TEST(Remesh, RepairsNonManifoldInputWithoutCrashing) {
  // Two spheres glued at one vertex plus a dangling fin sharing an edge three ways.
  Mesh a = test::icosphere(3, 1.0), b = test::icosphere(3, 1.0);
  const auto off = static_cast<std::uint32_t>(a.positions.size());
  for (Vec3& p : b.positions) p.x() += 2.0;
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (Tri t : b.faces) a.faces.push_back({t[0] + off, t[1] + off, t[2] + off});
  const Tri f0 = a.faces[0];
  a.positions.emplace_back(0, 0, 3);
  a.faces.push_back({f0[0], f0[1], static_cast<std::uint32_t>(a.positions.size() - 1)});
  const RemeshResult r = remesh(a, RemeshOptions{});
  EXPECT_GT(r.report.non_manifold_vertices_split, 0u);
  EXPECT_GT(r.report.non_manifold_edges_opened, 0u);
  EXPECT_NO_THROW(validate(r.mesh, "remeshed"));
  for (const Vec3& p : r.mesh.positions) EXPECT_TRUE(p.allFinite());
}

TEST(Remesh, Errors) {
  EXPECT_THROW(remesh(Mesh{}), MeshError);
  RemeshOptions o;
  o.target_vertices = 2;
  EXPECT_THROW(remesh(test::cube(), o), MeshError);
}

TEST(Remesh, RealFramesStayManifoldWithTheirCharts) {
  const auto liam = test::data_dir() / "liam_volumetric_uvol/geometry_draco/00000.drc";
  const auto cat = test::data_dir() / "tosca_cat_kernelmatching/cat0.off";
  if (!std::filesystem::exists(liam) || !std::filesystem::exists(cat))
    GTEST_SKIP() << "data not found: " << liam;
  const Mesh l = read_mesh(liam);
  const RemeshResult rl = remesh(l, RemeshOptions{});
  const TopologyReport tl = analyze_topology(rl.mesh), tin = analyze_topology(l);
  EXPECT_TRUE(tl.closed());
  EXPECT_TRUE(tl.manifold());
  EXPECT_EQ(tl.components, tin.components);
  EXPECT_EQ(tl.degenerate_faces, 0u);  // the capture's 820 zero-area faces are gone
  EXPECT_GE(tl.uv_charts, tin.uv_charts - 10);
  EXPECT_GT(rl.report.fraction_min_angle_ok, 0.95);
  // The vertex target (half the input's) is met to a few percent.
  EXPECT_NEAR(static_cast<double>(rl.mesh.positions.size()), 0.5 * static_cast<double>(l.positions.size()),
              0.05 * static_cast<double>(l.positions.size()));
  // Texture: the UV at random points of the output against the input's UV at
  // the nearest point, in texels of Liam's 1024 x 1024 texture. A small share
  // of points lie next to a seam, where the nearest input point can be on the
  // other chart; the bulk must be well under a texel.
  const TriangleBvh bvh(l);
  SamplingOptions so;
  so.count = 20000;
  const SurfaceSamples s = sample_surface(rl.mesh, so);
  std::vector<double> texels;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Tri& pt = rl.mesh.faces[s.faces[i]];
    const Tri& ut = rl.mesh.uv_faces[s.faces[i]];
    const Vec3 b = closest_point_on_triangle(s.points[i], rl.mesh.positions[pt[0]], rl.mesh.positions[pt[1]],
                                             rl.mesh.positions[pt[2]]);
    const Vec2 ours = b[0] * rl.mesh.uvs[ut[0]] + b[1] * rl.mesh.uvs[ut[1]] + b[2] * rl.mesh.uvs[ut[2]];
    texels.push_back(1024.0 * (ours - uv_at(l, bvh, s.points[i])).norm());
  }
  std::sort(texels.begin(), texels.end());
  EXPECT_LT(texels[texels.size() / 2], 0.5);
  EXPECT_LT(texels[texels.size() * 95 / 100], 1.5);
  EXPECT_LT(texels[texels.size() * 98 / 100], 3.0);
  const Mesh c = read_mesh(cat);
  const RemeshResult rc = remesh(c, RemeshOptions{});
  const TopologyReport tc = analyze_topology(rc.mesh);
  EXPECT_GT(tc.boundary_edges, 0u);  // TOSCA's holes (the eyes) stay holes
  EXPECT_TRUE(tc.manifold());
  EXPECT_GT(rc.report.fraction_min_angle_ok, 0.995);
  CompareOptions co;
  co.sampling.count = 50000;
  const Comparison cc = compare(c, rc.mesh, co);
  EXPECT_LT(cc.surface->hausdorff(), 0.005 * cc.ref_diagonal);  // 0.75 of 223.5 measured
}

}  // namespace
}  // namespace tempomesh

namespace tempomesh {
namespace {

TEST(Remesh, NoFlatFaceOnLiam) {
  // Liam at ratio 0.5, UV seams kept. Frame 50: two vertices ended at one point
  // (the collapse rules for lines and corners kept them apart) and both faces of
  // their zero-length edge had zero area. Frames 225 and 249: two seams along
  // one straight line left flat caps between them (smallest angle 0, largest
  // 180 degrees). All 250 frames were checked once: smallest angle 0.089 degrees.
  for (const char* name : {"00050.drc", "00225.drc", "00249.drc"}) {
    const auto frame = test::data_dir() / "liam_volumetric_uvol/geometry_draco" / name;
    if (!std::filesystem::exists(frame)) GTEST_SKIP() << "data not found: " << frame;
    RemeshOptions o;
    o.target_ratio = 0.5;
    const Mesh m = remesh(read_mesh(frame), o).mesh;
    std::size_t flat = 0;
    for (const Tri& t : m.faces) {
      const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
      const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
      flat += (b - a).cross(c - a).norm() <= 1e-5 * longest2;  // height <= 1e-5 of the longest side
    }
    EXPECT_EQ(flat, 0u) << name;
  }
}

}  // namespace
}  // namespace tempomesh

namespace tempomesh {
namespace {

TEST(Remesh, WithoutSeamsEachFaceTakesItsNearestChartsUvs) {
  // A cube with six UV charts remeshed without keeping the seams: a face inside
  // one side of the cube gets that side's UVs (looked up in the chart of its
  // own nearest input face, not in one chart for the whole component).
  const Mesh in = test::cube(2.0, true);
  RemeshOptions o;
  o.target_edge = 0.25;
  o.keep_uv_seams = false;
  o.feature_angle = 0.0;  // no features either: one region for the whole cube
  const Mesh out = remesh(in, o).mesh;
  ASSERT_TRUE(out.has_uvs());
  const TriangleBvh bvh(in);
  std::size_t inside = 0;
  double worst = 0.0;
  for (std::size_t f = 0; f < out.faces.size(); ++f) {
    const Tri& t = out.faces[f];
    // On one side of the cube ([0, 2]^3): a coordinate at 0 or 2 for all three
    // corners, the others away from the cube's edges.
    int side = -1;
    for (int a = 0; a < 3; ++a) {
      bool all = true;
      for (int k = 0; k < 3; ++k) all = all && std::abs(std::abs(out.positions[t[k]][a] - 1.0) - 1.0) < 1e-9;
      if (all) side = a;
    }
    if (side < 0) continue;
    bool interior = true;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        if (a != side && std::abs(out.positions[t[k]][a] - 1.0) > 0.7) interior = false;
    if (!interior) continue;
    ++inside;
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, (out.uvs[out.uv_faces[f][k]] - uv_at(in, bvh, out.positions[t[k]])).norm());
  }
  EXPECT_GT(inside, 50u);
  EXPECT_LT(worst, 1e-6);
}

}  // namespace
}  // namespace tempomesh

namespace tempomesh {
namespace {

/// A flat sheet cut along y = 0 by a zero-width strip: the row above (x = i h)
/// and the row below (x = (i + 1/2) h) lie on one line and are joined by flat
/// triangles. Three UV charts (above, strip, below), so both rows are seams.
Mesh sheet_with_flat_strip(int n, int rows, double h) {
  Mesh m;
  auto add = [&](double x, double y) {
    m.positions.push_back({x, y, 0.0});
    m.uvs.push_back({x, y});  // one UV per vertex and chart: the charts share no UV index
    return static_cast<std::uint32_t>(m.positions.size() - 1);
  };
  auto face = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    m.faces.push_back({a, b, c});
    m.uv_faces.push_back({a, b, c});
  };
  // Above: rows j = 0..rows at y = j h; below: rows j = 0..rows at y = -j h, shifted by h / 2.
  std::vector<std::vector<std::uint32_t>> up(rows + 1), down(rows + 1);
  for (int j = 0; j <= rows; ++j) {
    for (int i = 0; i <= n; ++i) up[j].push_back(add(i * h, j * h));
    for (int i = 0; i < n; ++i) down[j].push_back(add((i + 0.5) * h, -j * h));
  }
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < n; ++i) {
      face(up[j][i], up[j][i + 1], up[j + 1][i + 1]);
      face(up[j][i], up[j + 1][i + 1], up[j + 1][i]);
    }
    for (int i = 0; i + 1 < n; ++i) {
      face(down[j][i], down[j + 1][i], down[j + 1][i + 1]);
      face(down[j][i], down[j + 1][i + 1], down[j][i + 1]);
    }
  }
  // The strip's own copies of the two rows (its own chart), then its flat triangles.
  const std::size_t first_uv = m.uvs.size();
  for (int i = 0; i <= n; ++i) m.uvs.push_back({i * h, 0.0});
  for (int i = 0; i < n; ++i) m.uvs.push_back({(i + 0.5) * h, 0.0});
  auto uv_up = [&](int i) { return static_cast<std::uint32_t>(first_uv + i); };
  auto uv_down = [&](int i) { return static_cast<std::uint32_t>(first_uv + n + 1 + i); };
  for (int i = 0; i < n; ++i) {
    m.faces.push_back({up[0][i + 1], up[0][i], down[0][i]});
    m.uv_faces.push_back({uv_up(i + 1), uv_up(i), uv_down(i)});
    if (i + 1 < n) {
      m.faces.push_back({up[0][i + 1], down[0][i], down[0][i + 1]});
      m.uv_faces.push_back({uv_up(i + 1), uv_down(i), uv_down(i + 1)});
    }
  }
  return m;
}

TEST(Remesh, NoFlatFaceBetweenTwoSeamsOnOneLine) {
  // Two constrained lines along one straight line with flat triangles between
  // them (Liam frames 225 and 249 at ratio 0.5): the line and chart rules kept
  // them, and flat caps (smallest angle 0, largest 180 degrees) were left.
  const Mesh in = sheet_with_flat_strip(24, 6, 0.25);
  validate(in, "sheet");
  RemeshOptions o;
  o.target_edge = 0.5;
  const RemeshResult r = remesh(in, o);
  const Mesh& m = r.mesh;
  std::size_t flat = 0;
  for (const Tri& t : m.faces) {
    const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const double longest =
        std::sqrt(std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()}));
    flat += (b - a).cross(c - a).norm() / longest <= 1e-4 * longest;  // height <= 1e-4 of the longest side
  }
  EXPECT_EQ(flat, 0u);
  EXPECT_GT(r.report.min_angle, 1.0);
  // The sheet keeps its outline (a corner may be cut within the collapse error bound, 0.25 L: measured
  // 0.0156 of 17.6) and folds nowhere: every face faces +z.
  double area = 0.0, inverted = 0.0;
  for (const Tri& t : m.faces) {
    const double z = (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).z();
    area += 0.5 * z;
    inverted += z < 0;
  }
  EXPECT_NEAR(area, 6.0 * 1.5 + 5.75 * 1.5, 0.025);
  EXPECT_EQ(inverted, 0);
}

}  // namespace
}  // namespace tempomesh
