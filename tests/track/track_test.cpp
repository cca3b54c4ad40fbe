#include "tempomesh/track/track.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/sample/sample.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/distance.h"

#include <gtest/gtest.h>

#include <limits>

namespace tempomesh {
namespace {

SampleOptions small_sample() {
  SampleOptions o;
  o.frames = 12;
  o.target_faces = 8000;
  return o;
}

/// Every frame tracked, in order (checked), whatever the placement.
std::vector<TrackedFrame> run(const std::vector<Mesh>& frames, const TrackOptions& o) {
  Tracker t(o);
  std::vector<TrackedFrame> out;
  auto take = [&](std::vector<TrackedFrame> batch) {
    for (TrackedFrame& f : batch) {
      EXPECT_EQ(f.frame, out.size());
      out.push_back(std::move(f));
    }
  };
  for (const Mesh& m : frames) take(t.push(m));
  take(t.finish());
  EXPECT_EQ(out.size(), frames.size());
  return out;
}

std::vector<TrackedFrame> run(const SampleFigure& fig, std::size_t frames, TrackOptions o,
                              KeyPlacement placement = KeyPlacement::first) {
  o.key_placement = placement;
  std::vector<Mesh> meshes;
  for (std::size_t i = 0; i < frames; ++i) meshes.push_back(fig.frame(i).mesh);
  return run(meshes, o);
}

TEST(Track, KeyFramesComeByInterval) {
  const SampleFigure fig(small_sample());
  TrackOptions o;
  o.key_interval = 3;
  o.max_error = 1e9;
  o.key_placement = KeyPlacement::first;
  Tracker one(o);
  EXPECT_EQ(one.push(fig.frame(0).mesh).size(), 1u);  // frame by frame
  const auto f = run(fig, 7, o);
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_EQ(f[i].key, i % 3 == 0) << i;
    EXPECT_EQ(f[i].key_index, i - i % 3) << i;
    if (i == 0)
      EXPECT_EQ(f[i].rule, KeyRule::first);
    else if (i % 3 == 0)
      EXPECT_EQ(f[i].rule, KeyRule::interval);
    else
      EXPECT_EQ(f[i].rule, KeyRule::none);
  }
  // A group shares the key's connectivity and UVs; only positions change.
  EXPECT_EQ(f[1].mesh.faces, f[0].mesh.faces);
  EXPECT_EQ(f[2].mesh.uv_faces, f[0].mesh.uv_faces);
  EXPECT_EQ(f[2].mesh.uvs, f[0].mesh.uvs);
  EXPECT_NE(f[2].mesh.positions, f[0].mesh.positions);
  EXPECT_NE(f[3].mesh.faces, f[0].mesh.faces);  // a new key: its own remeshing
  for (const TrackedFrame& t : f) {
    EXPECT_EQ(t.remeshed, t.key);
    EXPECT_EQ(t.remeshed_index, t.key_index);
    EXPECT_EQ(t.frame_bvh == nullptr, t.remeshed);
  }
}

TEST(Track, TheDefaultRemeshesEachGroupsMiddleFrameAndDeformsItBothWays) {
  const SampleFigure fig(small_sample());
  TrackOptions o;
  o.key_interval = 5;
  o.max_error = 1e9;
  Tracker held(o);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(held.push(fig.frame(i).mesh).empty()) << i;
  EXPECT_EQ(held.push(fig.frame(4).mesh).size(), 5u);  // the group, when it is whole
  const auto f = run(fig, 12, o, KeyPlacement::centre);
  // Groups [0, 5), [5, 10), [10, 12), remeshed at their middle frames.
  const std::size_t first[] = {0, 0, 0, 0, 0, 5, 5, 5, 5, 5, 10, 10};
  const std::size_t middle[] = {2, 2, 2, 2, 2, 7, 7, 7, 7, 7, 10, 10};
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_EQ(f[i].key_index, first[i]) << i;
    EXPECT_EQ(f[i].remeshed_index, middle[i]) << i;
    EXPECT_EQ(f[i].key, i == first[i]) << i;
    EXPECT_EQ(f[i].remeshed, i == middle[i]) << i;
    EXPECT_EQ(f[i].rule, i == 0 ? KeyRule::first : i == first[i] ? KeyRule::interval : KeyRule::none) << i;
    EXPECT_EQ(f[i].frame_bvh == nullptr, f[i].remeshed) << i;
    EXPECT_EQ(f[i].mesh.faces, f[first[i]].mesh.faces) << i;
    EXPECT_EQ(f[i].mesh.uvs, f[first[i]].mesh.uvs) << i;
    // Each frame where it belongs: on its own input (the key frames too, deformed).
    const TriangleBvh bvh(fig.frame(i).mesh, /*signs=*/false);
    EXPECT_LT(cloud_to_mesh(f[i].mesh.positions, bvh).stats.mean_abs,
              0.002 * bounding_box(fig.frame(i).mesh).diagonal())
        << i;
  }
  EXPECT_NE(f[0].mesh.positions, f[2].mesh.positions);
  EXPECT_NE(f[5].mesh.faces, f[0].mesh.faces);
}

TEST(Track, ARuleFiringBackwardsOrForwardsCutsTheCentredGroup) {
  // Spheres, and a ring first (then last): the ring's topology, one frame, ends the group.
  TrackOptions o;
  o.key_interval = 5;
  o.max_error = 1e9;
  o.topology_frames = 1;
  std::vector<Mesh> frames;
  for (int i = 0; i < 5; ++i) {
    Mesh m = test::icosphere(3 + i % 2);  // another triangulation every frame
    for (Vec3& p : m.positions) p *= 1.0 + 0.01 * i;
    frames.push_back(std::move(m));
  }
  std::vector<Mesh> before = frames;
  before[0] = test::torus(40);
  // The group [0, 5) around frame 2 loses frame 0 going backwards: frame 0 is a group of its
  // own, and frame 1 starts the next (the rule that fired, on the frame before it).
  auto f = run(before, o);
  EXPECT_TRUE(f[0].key && f[0].remeshed);
  EXPECT_EQ(f[0].rule, KeyRule::first);
  EXPECT_TRUE(f[1].key);
  EXPECT_FALSE(f[1].remeshed);
  EXPECT_EQ(f[1].rule, KeyRule::topology);
  for (std::size_t i = 1; i < 5; ++i) {
    EXPECT_EQ(f[i].key_index, 1u) << i;
    EXPECT_EQ(f[i].remeshed_index, 2u) << i;
  }
  // Going forwards: frame 4 starts a group.
  std::vector<Mesh> after = frames;
  after[4] = test::torus(40);
  f = run(after, o);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(f[i].key_index, 0u) << i;
    EXPECT_EQ(f[i].remeshed_index, 2u) << i;
  }
  EXPECT_TRUE(f[4].key && f[4].remeshed);
  EXPECT_EQ(f[4].rule, KeyRule::topology);
  // A track lost everywhere: every frame its own group, whichever way.
  o.max_error = 1e-9;
  o.key_topology = false;
  f = run(frames, o);
  for (const TrackedFrame& t : f) EXPECT_TRUE(t.key && t.remeshed) << t.frame;
}

TEST(Track, FollowsTheSamplesFastSwingWithoutAKeyFrame) {
  // The default sample's frames 40-44, where arms and legs swing fastest. With the defaults (the
  // middle frame remeshed and deformed both ways) the group holds, every frame within the bound.
  // (Until issue 40 the tracker as it was before issue 17 lost a hand here: the web the sample's
  // grid bridged between forearm and hip in some frames and not in others, gone since its arms
  // hang clear of its body.)
  const SampleFigure fig{SampleOptions{}};
  std::vector<Mesh> frames;
  for (std::size_t i = 40; i < 45; ++i) frames.push_back(fig.frame(i).mesh);
  TrackOptions o;
  o.key_interval = 5;
  const auto f = run(frames, o);
  const TrackedFrame& key = f.at(2);
  ASSERT_TRUE(key.remeshed);
  const double bound = std::max(0.002 * bounding_box(frames[2]).diagonal(), 0.2 * edge_stats(key.mesh).mean);
  for (const TrackedFrame& t : f) {
    EXPECT_EQ(t.key, t.frame == 0) << t.frame << ": " << key_rule_name(t.rule);
    if (t.remeshed) continue;
    EXPECT_LT(t.error, bound) << t.frame;
    EXPECT_LE(static_cast<double>(t.error_outliers),
              o.max_error_share * static_cast<double>(t.mesh.positions.size()))
        << t.frame;
    EXPECT_EQ(t.deform.folded_faces, 0u) << t.frame;
  }
}

TEST(Track, ATopologyChangeMakesAKeyFrameAndARetriangulationDoesNot) {
  // Default rules: a change of face count alone is no reason.
  TrackOptions o;
  o.max_error = 1e9;                      // the sphere's key fits a ring badly: not the rule under test
  o.key_placement = KeyPlacement::first;  // frame by frame
  Tracker t(o);
  // The same sphere in another triangulation (four times the faces), a little larger.
  Mesh finer = test::icosphere(4);
  for (Vec3& p : finer.positions) p *= 1.01;
  EXPECT_EQ(t.push(test::icosphere(3)).at(0).rule, KeyRule::first);
  const TrackedFrame same = t.push(finer).at(0);
  EXPECT_FALSE(same.key) << key_rule_name(same.rule);
  // A ring in its place (genus 1) for two frames: a blip, no reason; for three: a key frame.
  EXPECT_NE(t.push(test::torus(40)).at(0).rule, KeyRule::topology);
  EXPECT_NE(t.push(test::torus(44)).at(0).rule, KeyRule::topology);
  EXPECT_NE(t.push(finer).at(0).rule, KeyRule::topology);
  EXPECT_NE(t.push(test::torus(40)).at(0).rule, KeyRule::topology);
  EXPECT_NE(t.push(test::torus(44)).at(0).rule, KeyRule::topology);
  const TrackedFrame ring = t.push(test::torus(48)).at(0);
  EXPECT_TRUE(ring.key);
  EXPECT_EQ(ring.rule, KeyRule::topology);
  // Off: the ring is no reason by itself (the error rules decide).
  o.key_topology = false;
  Tracker off(o);
  off.push(test::icosphere(3)).at(0);
  EXPECT_NE(off.push(test::torus(40)).at(0).rule, KeyRule::topology);
}

TEST(Track, OtherRulesFire) {
  const SampleFigure fig(small_sample());
  TrackOptions o;
  o.key_face_delta = 0;  // the paper's rule: every frame has its own face count
  o.max_error = 1e9;
  auto f = run(fig, 3, o);
  EXPECT_EQ(f[1].rule, KeyRule::face_delta);
  EXPECT_EQ(f[2].rule, KeyRule::face_delta);
  o = TrackOptions{};
  o.key_distance = 1e-6;  // the paper's rule
  o.max_error = 1e9;
  f = run(fig, 2, o);
  EXPECT_EQ(f[1].rule, KeyRule::distance);
  EXPECT_GT(f[1].extreme_distance, 0.0);
  o = TrackOptions{};
  o.max_error = 1e-6;
  f = run(fig, 2, o);
  EXPECT_EQ(f[1].rule, KeyRule::error);
  EXPECT_GT(f[1].deform_error, 1e-6);
  // A local failure: with a bound between the mean and the largest distance,
  // the mean alone (share 1) lets the frame pass; any outlier (share 0) does not.
  o = TrackOptions{};
  o.max_error_share = 1.0;
  f = run(fig, 2, o);
  ASSERT_FALSE(f[1].key);
  ASSERT_LT(f[1].error, f[1].error_max);
  o.max_error = 0.5 * (f[1].error + f[1].error_max);
  EXPECT_FALSE(run(fig, 2, o)[1].key);
  o.max_error_share = 0.0;
  const auto local = run(fig, 2, o);
  EXPECT_EQ(local[1].rule, KeyRule::error);
  EXPECT_GT(local[1].error_outliers, 0u);
  // A small part far off: the 99.9th percentile beyond `lost_part_bounds` bounds makes a key
  // frame although the share rule is off and the mean is within the bound.
  o = TrackOptions{};
  o.max_error_share = 1.0;
  o.lost_part_bounds = 0.0;
  const auto far = run(fig, 2, o);
  ASSERT_FALSE(far[1].key);
  ASSERT_GT(far[1].error_p999, 1.1 * far[1].error);
  ASSERT_LE(far[1].error_p999, far[1].error_max);
  o.max_error = 1.05 * far[1].error;
  o.lost_part_bounds = 1.1 * far[1].error_p999 / o.max_error;
  EXPECT_FALSE(run(fig, 2, o)[1].key);
  o.lost_part_bounds = 0.9 * far[1].error_p999 / o.max_error;
  EXPECT_EQ(run(fig, 2, o)[1].rule, KeyRule::error);
  o = TrackOptions{};
  o.key_interval = 0;
  EXPECT_THROW(Tracker{o}, MeshError);
}

TEST(Track, APartTheKeyDoesNotCoverMakesAKeyFrame) {
  // Frame 1 is frame 0 plus a second body beside it (a part that split off,
  // an object picked up): the deformed key stays on frame 0's shape, its own
  // vertices all close to the frame, but a quarter of the frame is uncovered.
  const SampleFigure fig(small_sample());
  const Mesh f0 = fig.frame(0).mesh;
  Mesh f1 = f0;
  const double width = bounding_box(f0).extent().x();
  const auto n = static_cast<std::uint32_t>(f0.positions.size());
  Mesh blob = f0;
  for (Vec3& p : blob.positions) p = f0.positions[0] + 0.3 * (p - f0.positions[0]) + Vec3(1.5 * width, 0, 0);
  for (const Vec3& p : blob.positions) f1.positions.push_back(p);
  for (const Tri& t : blob.faces) f1.faces.push_back({t[0] + n, t[1] + n, t[2] + n});
  if (f1.has_uvs()) {
    const auto nuv = static_cast<std::uint32_t>(f0.uvs.size());
    for (const Vec2& u : blob.uvs) f1.uvs.push_back(u);
    for (const Tri& t : blob.uv_faces) f1.uv_faces.push_back({t[0] + nuv, t[1] + nuv, t[2] + nuv});
  }
  f1.normals.clear();
  f1.normal_faces.clear();
  TrackOptions o;
  o.key_topology = false;  // nor the new part
  o.key_placement = KeyPlacement::first;
  Tracker t(o);
  const TrackedFrame k = t.push(f0).at(0);
  EXPECT_LT(k.uncovered, f0.positions.size() / 10);  // the key covers most of its own frame (the baseline)
  EXPECT_LT(k.uncovered_patch, 0.01);                // scattered: no patch of 1 % of the area
  const TrackedFrame r = t.push(f1).at(0);
  EXPECT_EQ(r.rule, KeyRule::coverage);
  EXPECT_GE(r.uncovered, blob.positions.size() * 9 / 10);
  EXPECT_GT(r.uncovered_patch, 0.05);  // the blob, one patch (0.3^2 of the body's area)
  // With the topology rule, the new part is the reason.
  o.key_topology = true;
  o.topology_frames = 1;
  Tracker with(o);
  with.push(f0);
  EXPECT_EQ(with.push(f1).at(0).rule, KeyRule::topology);
  EXPECT_LT(r.deform_error, 0.5 * bounding_box(f0).diagonal());
}

TEST(Track, FollowsTheSampleWithinTheIssueTargets) {
  // Ground truth: a key vertex's rest point (interpolated from the key frame's
  // input vertices) posed in each frame is where the tracked vertex belongs.
  // The default sample (20 000 faces per frame). The first three frames after
  // a key meet the issue's figures (correspondence <= 0.5 %, surface <= 0.05 %
  // of the diagonal); later ones drift along the torso (see docs/BENCHMARKS.md).
  const SampleFigure fig{SampleOptions{}};
  TrackOptions o;
  o.key_interval = 100;
  o.max_error = 1e9;
  o.key_placement = KeyPlacement::first;
  Tracker t(o);
  const SampleFrame f0 = fig.frame(0);
  const TrackedFrame k = t.push(f0.mesh).at(0);
  const TriangleBvh bvh0(f0.mesh);
  std::vector<Vec3> rest(k.mesh.positions.size());
  for (std::size_t v = 0; v < rest.size(); ++v) {
    const ClosestPoint c = bvh0.closest(k.mesh.positions[v]);
    const Tri& tri = f0.mesh.faces[c.face];
    rest[v] = c.barycentric[0] * f0.rest[tri[0]] + c.barycentric[1] * f0.rest[tri[1]] +
              c.barycentric[2] * f0.rest[tri[2]];
  }
  const BoundingBox box = bounding_box(f0.mesh);
  const double diag = (box.max - box.min).norm();
  for (std::size_t i = 1; i < 4; ++i) {
    const SampleFrame fi = fig.frame(i);
    const TrackedFrame r = t.push(fi.mesh).at(0);
    ASSERT_FALSE(r.key) << i;
    double err = 0.0;
    for (std::size_t v = 0; v < rest.size(); ++v) err += (r.mesh.positions[v] - fig.pose(rest[v], i)).norm();
    err /= static_cast<double>(rest.size());
    EXPECT_LT(err, 0.005 * diag) << "frame " << i;  // correspondence error <= 0.5 % of the diagonal
    CompareOptions co;
    co.sampling.count = 100000;
    const Comparison c = compare(fi.mesh, r.mesh, co);
    EXPECT_LT(c.surface->mean(), 0.0005 * diag) << "frame " << i;  // surface distance <= 0.05 %
    EXPECT_EQ(r.deform.folded_faces, 0u);
  }
}

}  // namespace
}  // namespace tempomesh
