// Tracking (the paper's Sections 3.2 and 3.5): frames are cut into groups that
// share one connectivity; one frame of each group is remeshed, and every other
// frame of the group is that remesh deformed onto it, each starting from its
// neighbour's result, until a rule calls for a new group. The paper remeshes a
// group's first frame; by default the middle one is remeshed and deformed
// forwards and backwards (`KeyPlacement`).
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/correspond/correspond.h"
#include "tempomesh/deform/deform.h"
#include "tempomesh/remesh/remesh.h"
#include "tempomesh/spatial/bvh.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// Which frame of a group is remeshed (`TrackOptions::key_placement`).
enum class KeyPlacement {
  /// The paper's: the group's first frame, deformed forwards; frames come out as they go in.
  first,
  /// The middle frame of the group, deformed forwards to its end and backwards to its start: a
  /// deformation drifts with its distance from the remeshed frame (on the built-in sample 0.13 %
  /// of the diagonal one frame away, 0.74 % fourteen frames away), so that the farthest frame
  /// is half as far. The tracker holds up to `key_interval` input frames and returns them a
  /// group at a time, in order. A frame the backward deformation loses starts the group after
  /// it; the frames before form groups of their own.
  centre,
};

/// Options for `Tracker`. Lengths in the sequence's units.
struct TrackOptions {
  /// A new key frame after this many frames since the last one (at most this many frames in a
  /// group). Default 30 (1 s at 30 fps): with `KeyPlacement::centre` no frame is farther than
  /// 15 frames from its group's remeshed frame, as far as in the paper's 15-frame groups
  /// remeshed at their first frame (docs/BENCHMARKS.md: issue 17).
  int key_interval = 30;
  /// Which frame of each group is remeshed. Default `KeyPlacement::centre`.
  KeyPlacement key_placement = KeyPlacement::centre;
  /// The paper's distance rule, off by default: a new key frame when the key's six extreme
  /// points, deformed onto the frame, are farther than this in sum from the frame's own extent
  /// along their axes (the shape changed: a limb moved out, an arm was raised). 0: 20 cm in the
  /// sequence's units (`guess_units` of the bounding box), 10 % of the bounding-box diagonal
  /// when the units are unknown. Off, because a limb that moves out is followed by the
  /// deformation and checked by the error and coverage rules; the extreme-point sum says only
  /// that the pose changed.
  std::optional<double> key_distance;
  /// The paper's face-count rule, off by default: a new key frame when the face counts of key
  /// and current frame differ by more than this (the paper: 1000). Off, because a capture's
  /// triangulation density wobbles from frame to frame over the same surface; what the key's
  /// connectivity cannot represent is a change of topology (`key_topology`).
  std::optional<std::size_t> key_face_delta;
  /// ... or when the frame's topology (`topology_signature`: the Euler characteristic and
  /// boundary loops of each part that matters, handles with a short loop round them closed)
  /// differs from the key frame's for `topology_frames` frames in a row. Default on.
  bool key_topology = true;
  /// What `key_topology` counts as a part and as a hole.
  TopologySignatureOptions topology;
  /// A topology change must last this many frames in a row (the key frame is the last of
  /// them): a reconstruction's blip, a tunnel that opens and closes again, is not a reason
  /// (Liam: five one-frame changes and one of two frames in 250). Default 3.
  int topology_frames = 3;
  /// ... or when the deformed key misses the frame: mean unsigned distance of its
  /// vertices to the frame above this, or more than `max_error_share` of its
  /// vertices farther than this (a local failure: a hand leaving the face, a part
  /// the fit could not follow); or (the coverage rule) when the frame's vertices farther than
  /// this from the deformed key form a connected patch larger than that share of the frame's
  /// area, beyond what the key left uncovered of its own frame (a part of the frame it does
  /// not reach: one patch; the triangulations' differences at creases and tips are scattered
  /// vertices). 0: 0.2 % of the key's bounding-box diagonal or a fifth of its mean edge,
  /// whichever is larger.
  double max_error = 0.0;
  /// See `max_error`. Default 0.005 (64 vertices of a 12 800-vertex key: a
  /// region lost, not a few stragglers); 1 turns the local test off.
  double max_error_share = 0.005;
  /// ... or (a small part lost) when the 99.9th percentile of the deformed key's distances to the
  /// frame exceeds this many error bounds: a tail or a trunk tip left far off, on too few
  /// vertices for `max_error_share` (the Sumner elephant, frames 40-42: 45-55 bounds on 0.1-0.3 %
  /// of the vertices; tracked frames elsewhere reach 2-4.4 on the sample, the crane, the horse
  /// and the elephant). Default 10; 0 turns it off.
  double lost_part_bounds = 10.0;
  /// The coverage rule counts a frame's vertex as not reached when it is farther from the deformed
  /// key than the error bound or than this many times the 99th percentile of the key's own frame's
  /// distances to the key, whichever is larger: a coarse key's chords leave its own frame's
  /// vertices on a curved limb beyond the error bound, more or fewer of them as two triangulations
  /// fall (the sample at 3 000 faces, its key 700 vertices: 19 key frames in 60 by this rule with
  /// the error bound alone, 2 with this). Default 2; 0 leaves the error bound alone.
  double coverage_spread = 2.0;
  /// How key frames are remeshed (their connectivity and UVs are what the group shares).
  RemeshOptions remesh;
  /// How the key is deformed onto each frame.
  DeformOptions deform;
};

/// Why a frame became a key frame (starts a group). With `KeyPlacement::centre`, the rule that
/// ended the previous group fired on this frame going forwards, or on the frame before it going
/// backwards. The rules are objects in one list, checked in this order (track/key_rules.cpp).
enum class KeyRule { none = 0, first, interval, distance, face_delta, error, coverage, topology };
const char* key_rule_name(KeyRule r);

/// What tracking did with one frame.
struct TrackedFrame {
  Mesh mesh;              ///< The group's connectivity and UVs, this frame's positions.
  std::size_t frame = 0;  ///< This frame's index in the sequence.
  bool key = false;       ///< The group's first frame (a stream's key frame).
  bool remeshed = false;  ///< This frame's own remesh is the group's connectivity and UVs.
  KeyRule rule = KeyRule::none;
  std::size_t key_index = 0;       ///< The frame index of this frame's key frame (its group's first).
  std::size_t remeshed_index = 0;  ///< The frame index of its group's remeshed frame.
  /// The input frame (kept while the tracker held it: a caller needs it once the frame comes out).
  std::shared_ptr<const Mesh> input;
  /// Sum over the key's six extreme vertices, deformed, of how far this frame
  /// reaches beyond (or short of) them along their axes (the key's, turned with the frame).
  double extreme_distance = 0.0;
  /// Mean distance of the deformed key to this frame (also when the frame then became a key).
  double deform_error = 0.0;
  double error = 0.0;  ///< Mean unsigned distance of the output's vertices to the input frame.
  /// ... their 99.9th percentile (a part that lags: a hand the deformation did not follow
  /// shows here while the mean hardly moves), and their largest.
  double error_p999 = 0.0;
  double error_max = 0.0;
  std::size_t error_outliers =
      0;  ///< Vertices of the deformed key farther than the error bound from the frame.
  /// Vertices of the frame farther than the error bound from the deformed key (the coverage
  /// rule's measure: taken when the rules checked before it let the frame through, else 0).
  std::size_t uncovered = 0;
  /// The largest connected patch of them, as a share of the frame's area.
  double uncovered_patch = 0.0;
  DeformReport deform;  ///< For deformed frames.
  /// The tree the deformation looked this frame up in (built on the input frame), for callers
  /// that look the frame up again (re-baking its texture, texture/bake.h); null for the
  /// remeshed frame.
  std::shared_ptr<const TriangleBvh> frame_bvh;
  double seconds = 0.0;  ///< Remeshing or deformation, this frame.
  double remesh_seconds = 0.0;
};

/// A frame whose bounding-box diagonal is more than this many times the
/// previous frame's, or less than its 1/this, is refused (units changed).
inline constexpr double kMaxScaleJump = 10.0;

/// Tracks a sequence frame by frame; only the current key and its deformer are
/// held (with `KeyPlacement::centre`, also up to `key_interval` input frames),
/// never the whole sequence.
class Tracker {
 public:
  explicit Tracker(const TrackOptions& options = {});
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// Takes the next input frame; returns the frames tracked by now, in order: with
  /// `KeyPlacement::first` this one, with `centre` none or the next group (or more).
  std::vector<TrackedFrame> push(std::shared_ptr<const Mesh> frame);
  std::vector<TrackedFrame> push(const Mesh& frame) { return push(std::make_shared<const Mesh>(frame)); }
  /// After the last frame: the frames still held, tracked.
  std::vector<TrackedFrame> finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
