// Reads the real data sets of ../shared/data and checks the counts against
// what the files hold (their SOURCE.md, and draco_decoder where installed).
// Every test skips with a message when the data is absent.
#include "support/shapes.h"
#include "tempomesh/core/facing.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/gltf.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"

#include "support/data.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

using test::data_dir;

#define REQUIRE_DATA(rel)                        \
  const fs::path data_path = data_dir() / (rel); \
  if (!fs::exists(data_path))                    \
    GTEST_SKIP() << "data not found: " << data_path << " (set TEMPOMESH_DATA to ../shared/data)";

/// Counts lines starting with `prefix` in a text file.
std::size_t count_lines(const fs::path& p, const std::string& prefix) {
  std::ifstream in(p);
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) n += line.rfind(prefix, 0) == 0;
  return n;
}

TEST(SharedData, LiamAllFramesDraco) {
  REQUIRE_DATA("liam_volumetric_uvol/geometry_draco");
  const Sequence seq = Sequence::open(data_path.string());
  ASSERT_EQ(seq.size(), 250u);
  EXPECT_EQ(fs::path(seq.frame_name(249)).filename(), "00249.drc");
  std::size_t vmin = SIZE_MAX, vmax = 0, fmin = SIZE_MAX, fmax = 0;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const Mesh m = seq.load(i);
    vmin = std::min(vmin, m.positions.size());
    vmax = std::max(vmax, m.positions.size());
    fmin = std::min(fmin, m.faces.size());
    fmax = std::max(fmax, m.faces.size());
    ASSERT_TRUE(m.has_uvs()) << i;
    ASSERT_GT(m.uvs.size(), m.positions.size()) << i;  // UV seams: more UVs than positions
    const BoundingBox box = bounding_box(m);
    EXPECT_NEAR(box.max.y(), 1770.0, 60.0) << i;  // a person in millimetres
  }
  // SOURCE.md: 26 144-27 979 vertices, 52 288-55 958 triangles (its counts differ by a unit or two).
  EXPECT_NEAR(static_cast<double>(vmin), 26144.0, 5.0);
  EXPECT_NEAR(static_cast<double>(vmax), 27979.0, 5.0);
  EXPECT_NEAR(static_cast<double>(fmin), 52288.0, 10.0);
  EXPECT_NEAR(static_cast<double>(fmax), 55958.0, 10.0);
}

TEST(SharedData, LiamFramesAreClosedManifolds) {
  REQUIRE_DATA("liam_volumetric_uvol/geometry_draco");
  for (const char* f : {"00000.drc", "00100.drc"}) {
    const Mesh m = read_mesh(data_path / f);
    const TopologyReport t = analyze_topology(m);
    EXPECT_EQ(t.components, 1u) << f;
    EXPECT_EQ(t.boundary_edges, 0u) << f;
    EXPECT_EQ(t.non_manifold_edges, 0u) << f;
    EXPECT_GT(t.uv_charts, 1u) << f;
  }
}

TEST(SharedData, LiamFacesMinusZ) {
  // Liam faces -Z (his face, the texture's front, and the way his toes point): found so on
  // every 25th frame, within 20 degrees, from the geometry alone.
  REQUIRE_DATA("liam_volumetric_uvol/geometry_draco");
  for (int f = 0; f < 250; f += 25) {
    const Mesh m = read_mesh(data_path / fmt::format("{:05d}.drc", f));
    const FrontEstimate e = estimate_front(m);
    ASSERT_TRUE(e.found) << f;
    EXPECT_LT(e.front.z(), -std::cos(20.0 * 3.14159265 / 180.0)) << f << ": " << e.front.transpose();
    EXPECT_GT(e.confidence, 0.01) << f;
  }
}

TEST(SharedData, LiamMatchesDracoDecoder) {
  REQUIRE_DATA("liam_volumetric_uvol/geometry_draco/00100.drc");
  if (std::system("command -v draco_decoder >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "draco_decoder not installed";
  test::TempDir dir;
  const fs::path obj = dir / "ref.obj";
  const std::string cmd =
      "draco_decoder -i '" + data_path.string() + "' -o '" + obj.string() + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Mesh ours = read_mesh(data_path);
  const Mesh ref = read_mesh(obj);
  EXPECT_EQ(ours.positions.size(), count_lines(obj, "v "));
  EXPECT_EQ(ours.uvs.size(), count_lines(obj, "vt "));
  EXPECT_EQ(ours.faces.size(), count_lines(obj, "f "));
  ASSERT_EQ(ours.positions.size(), ref.positions.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < ours.positions.size(); ++i)
    worst = std::max(worst, (ours.positions[i] - ref.positions[i]).norm());
  EXPECT_LT(worst, 1e-3);
  EXPECT_EQ(ours.faces, ref.faces);
}

TEST(SharedData, VlasicCraneFrame) {
  REQUIRE_DATA("vlasic2008_crane/crane.tar.xz");
  test::TempDir dir;
  const std::string cmd = "tar -xJf '" + data_path.string() + "' -C '" + dir.path().string() +
                          "' crane/mesh_0000.obj crane/mesh_0174.obj";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Sequence seq = Sequence::open((dir.path() / "crane/mesh_%04d.obj").string());
  ASSERT_EQ(seq.size(), 2u);
  const Mesh a = seq.load(0), b = seq.load(1);
  EXPECT_EQ(a.positions.size(), 10002u);
  EXPECT_EQ(a.faces.size(), 20000u);
  EXPECT_EQ(a.faces, b.faces);  // fixed connectivity
  const TopologyReport t = analyze_topology(a);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.components, 1u);
}

TEST(SharedData, ToscaCatOff) {
  REQUIRE_DATA("tosca_cat_kernelmatching");
  const Mesh cat0 = read_mesh(data_path / "cat0.off");
  EXPECT_EQ(cat0.positions.size(), 27894u);
  EXPECT_EQ(cat0.faces.size(), 55712u);
  const TopologyReport t = analyze_topology(cat0);
  EXPECT_EQ(t.boundary_edges, 76u);
  EXPECT_EQ(t.edges, 83606u);  // the OFF header's edge count
  const Mesh cat6 = read_mesh(data_path / "cat6.off");
  EXPECT_EQ(cat6.positions.size(), 27894u);
  const Mesh c5 = read_mesh(data_path / "cat0_5k.off");
  EXPECT_EQ(c5.positions.size(), 5038u);
  EXPECT_EQ(c5.faces.size(), 10000u);
  EXPECT_NEAR(bounding_box(cat0).diagonal(), 223.5, 0.1);
}

TEST(SharedData, RaylibGlbCharactersBakeToFrames) {
  REQUIRE_DATA("skinned_gltf_raylib");
  struct Expect {
    const char* file;
    const char* clip;
    std::size_t frames_at_30;  // from the clip length in SOURCE.md
  };
  for (const Expect& e : {Expect{"greenman.glb", "1_idle", 76}, Expect{"Wizard.glb", "Walk", 38},
                          Expect{"robot.glb", "Robot_Dance", 101}, Expect{"girl.glb", "RunTrack", 31},
                          Expect{"RiggedFigure.glb", "", 39}}) {
    GltfAnimationOptions o;
    o.clip = e.clip;
    const GltfAnimation anim(data_path / e.file, o);
    EXPECT_NEAR(static_cast<double>(anim.frame_count()), static_cast<double>(e.frames_at_30), 1.0) << e.file;
    const Mesh rest = anim.rest();
    const Mesh first = anim.frame(0);
    const Mesh mid = anim.frame(anim.frame_count() / 2);
    EXPECT_EQ(first.faces, mid.faces) << e.file;
    EXPECT_EQ(first.positions.size(), rest.positions.size()) << e.file;
    // The character moves between the first and the middle frame.
    double moved = 0.0;
    for (std::size_t i = 0; i < first.positions.size(); ++i)
      moved = std::max(moved, (first.positions[i] - mid.positions[i]).norm());
    EXPECT_GT(moved, 1e-3 * bounding_box(rest).diagonal()) << e.file;
    EXPECT_NO_THROW(validate(mid, e.file));
  }
}

TEST(SharedData, RaylibFaceCountsMatchSource) {
  REQUIRE_DATA("skinned_gltf_raylib");
  // SOURCE.md triangle counts (glTF vertex counts are split at seams; we weld them).
  const std::vector<std::pair<const char*, std::size_t>> tris = {{"RiggedFigure.glb", 256},
                                                                 {"robot.glb", 3238},
                                                                 {"Wizard.glb", 5376},
                                                                 {"girl.glb", 561},
                                                                 {"greenman.glb", 356}};
  ReadOptions raw;
  raw.weld_positions = false;
  for (const auto& [file, n] : tris) {
    EXPECT_EQ(read_mesh(data_path / file, raw).faces.size(), n) << file;
    // Welding seams may collapse a few triangles whose corners share a position.
    const Mesh welded = read_mesh(data_path / file);
    EXPECT_LE(welded.faces.size(), n) << file;
    EXPECT_GE(welded.faces.size(), n - n / 100) << file;
  }
}

TEST(SharedData, ChickenComponents) {
  REQUIRE_DATA("cmu_sma_chicken_crossing/chickenCrossing.tar.xz");
  test::TempDir dir;
  const std::string cmd = "tar -xJf '" + data_path.string() + "' -C '" + dir.path().string() +
                          "' chickenCrossing/1.obj chickenCrossing/2.obj chickenCrossing/10.obj";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Sequence seq = Sequence::open((dir.path() / "chickenCrossing").string());
  ASSERT_EQ(seq.size(), 3u);
  EXPECT_EQ(fs::path(seq.frame_name(2)).filename(), "10.obj");  // numeric order
  const Mesh m = seq.load(0);
  EXPECT_EQ(m.positions.size(), 3030u);
  EXPECT_EQ(m.faces.size(), 5664u);
  const TopologyReport t = analyze_topology(m);
  EXPECT_EQ(t.components, 41u);
  EXPECT_EQ(t.boundary_edges, 294u);
}

TEST(SharedData, CliInfoReadsEveryFormat) {
  REQUIRE_DATA("");
  const std::vector<fs::path> files = {data_path / "liam_volumetric_uvol/geometry_draco/00000.drc",
                                       data_path / "tosca_cat_kernelmatching/cat0.off",
                                       data_path / "skinned_gltf_raylib/Wizard.glb"};
  for (const fs::path& f : files) {
    if (!fs::exists(f)) continue;
    const std::string cmd = std::string(TEMPOMESH_CLI) + " info --json '" + f.string() + "' >/dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << f;
  }
}

}  // namespace
}  // namespace tempomesh
