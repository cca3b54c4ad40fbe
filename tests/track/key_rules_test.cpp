// The tracker's key-frame rules (track/detail/key_rules.h), one object each in one list: the
// options choose which are in it and in which order they are checked; each fires on what it
// measures alone; the topology rule counts its frames in a row; the coverage is measured only
// when a rule asks for it.
#include "tempomesh/track/detail/key_rules.h"

#include "support/shapes.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

namespace tempomesh {
namespace {

using track::FrameCheck;
using track::KeyFacts;

std::vector<KeyRule> ids(const std::vector<std::unique_ptr<track::KeyFrameRule>>& rules) {
  std::vector<KeyRule> out;
  for (const auto& r : rules) out.push_back(r->id());
  return out;
}

TEST(KeyRules, TheOptionsChooseTheRulesAndTheirOrder) {
  TrackOptions o;
  EXPECT_EQ(ids(track::key_frame_rules(o)),
            (std::vector<KeyRule>{KeyRule::topology, KeyRule::error, KeyRule::coverage}));
  o.key_face_delta = 1000;
  o.key_distance = 0.0;
  o.key_topology = false;
  EXPECT_EQ(ids(track::key_frame_rules(o)), (std::vector<KeyRule>{KeyRule::face_delta, KeyRule::distance,
                                                                  KeyRule::error, KeyRule::coverage}));
}

TEST(KeyRules, EachFiresOnItsOwnMeasureTheFirstDecides) {
  const Mesh key = test::icosphere(2);
  TrackOptions o;
  o.key_face_delta = 10;
  o.key_distance = 1.0;
  KeyFacts facts;
  facts.key = &key;
  facts.input_faces = key.faces.size();
  facts.topology = topology_signature(key, o.topology);
  TopologySignatureOptions every = o.topology;
  every.min_handle_loop = 0;
  facts.handles = topology_signature(key, every);
  facts.key_distance = 1.0;
  facts.max_error = 0.01;
  auto rules = track::key_frame_rules(o);
  // Before the deformation: the same frame passes; one with far fewer faces is cut.
  FrameCheck same(facts, o, key);
  EXPECT_EQ(track::first_firing(rules, same, true), KeyRule::none);
  Mesh coarse = test::icosphere(1);
  FrameCheck fewer(facts, o, coarse);
  EXPECT_EQ(track::first_firing(rules, fewer, true), KeyRule::face_delta);
  // After it: the key deformed onto itself passes and has its coverage measured; a far
  // extreme-point distance, a mean error or folded faces each fire their rule, the distance first.
  FrameCheck fit(facts, o, key);
  fit.deformed = &key.positions;
  EXPECT_EQ(track::first_firing(rules, fit, false), KeyRule::none);
  EXPECT_TRUE(fit.measured_coverage());
  EXPECT_EQ(fit.coverage().vertices, 0u);
  FrameCheck moved = fit;
  moved.moved = 2.0;
  moved.error.mean_abs = 1.0;
  EXPECT_EQ(track::first_firing(rules, moved, false), KeyRule::distance);
  FrameCheck off(facts, o, key);
  off.deformed = &key.positions;
  off.error.mean_abs = 1.0;
  EXPECT_EQ(track::first_firing(rules, off, false), KeyRule::error);
  EXPECT_FALSE(off.measured_coverage());  // the error rule decided: the coverage was not measured
  FrameCheck folded(facts, o, key);
  folded.deformed = &key.positions;
  folded.folded_faces = 1;
  EXPECT_EQ(track::first_firing(rules, folded, false), KeyRule::error);
  // The coverage: the frame reaches out where the deformed key does not (a cap pushed out, a
  // tenth of the surface in one patch).
  Mesh pushed = key;
  std::size_t cap = 0;
  for (Vec3& p : pushed.positions)
    if (p.z() > 0.8) {
      p *= 1.5;
      ++cap;
    }
  FrameCheck uncovered(facts, o, pushed);
  uncovered.deformed = &key.positions;
  EXPECT_EQ(track::first_firing(rules, uncovered, false), KeyRule::coverage);
  EXPECT_EQ(uncovered.coverage().vertices, cap);
  EXPECT_GT(uncovered.coverage().patch_share, 0.05);
}

TEST(KeyRules, TheTopologyRuleCountsChangedFramesInARow) {
  const Mesh sphere = test::icosphere(2);
  Mesh two = sphere;  // two parts: a second sphere beside the first
  const auto n = static_cast<std::uint32_t>(sphere.positions.size());
  for (const Vec3& p : sphere.positions) two.positions.push_back(p + Vec3(3, 0, 0));
  for (const Tri& t : sphere.faces) two.faces.push_back({t[0] + n, t[1] + n, t[2] + n});
  TrackOptions o;
  o.topology_frames = 3;
  KeyFacts facts;
  facts.key = &sphere;
  facts.topology = topology_signature(sphere, o.topology);
  TopologySignatureOptions every = o.topology;
  every.min_handle_loop = 0;
  facts.handles = topology_signature(sphere, every);
  auto rules = track::key_frame_rules(o);
  const auto check = [&](const Mesh& frame) {
    FrameCheck f(facts, o, frame);
    return track::first_firing(rules, f, true);
  };
  EXPECT_EQ(check(two), KeyRule::none);
  EXPECT_EQ(check(two), KeyRule::none);
  EXPECT_EQ(check(sphere), KeyRule::none);  // a blip: the count starts again
  EXPECT_EQ(check(two), KeyRule::none);
  EXPECT_EQ(check(two), KeyRule::none);
  EXPECT_EQ(check(two), KeyRule::topology);  // the third changed frame in a row
  // Another run has its own count.
  auto other = track::key_frame_rules(o);
  FrameCheck f(facts, o, two);
  EXPECT_EQ(track::first_firing(other, f, true), KeyRule::none);
}

}  // namespace
}  // namespace tempomesh
