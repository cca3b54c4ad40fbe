// The key-frame rules of the tracker (track/track.h), each a small object in one list: a rule
// looks at a frame being followed from the current key (before the deformation, or after it with
// the deformed key's measures) and says whether the frame must start a new group. The interval
// and the first frame are the tracker's own schedule. Adding a rule touches this file's
// implementation (the rule and its line in `key_frame_rules`) and the `KeyRule` it reports.
// Private to the track stage.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/correspond/correspond.h"
#include "tempomesh/deform/deform.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/track/track.h"

#include <memory>
#include <optional>
#include <vector>

namespace tempomesh::track {

/// A frame's vertices farther than the error bound from a surface: how many, and the largest
/// connected patch of them as a share of the frame's area (a part the surface does not reach is
/// one patch; the triangulations' differences at creases and tips are scattered vertices).
struct Coverage {
  std::size_t vertices = 0;
  double patch_share = 0.0;
};
Coverage measure_coverage(const Mesh& frame, const TriangleBvh& surface, double max_error);
/// The same from the frame's vertices' distances to the surface.
Coverage measure_coverage(const Mesh& frame, const std::vector<double>& distances, double max_error);

/// The key frame the rules compare with: what they need of it, fixed for its group.
struct KeyFacts {
  const Mesh* key = nullptr;    ///< The remeshed key (connectivity, UVs, positions at its frame).
  std::size_t input_faces = 0;  ///< Of its input frame.
  TopologySignature topology;   ///< Of its input frame, small handles closed.
  TopologySignature handles;    ///< ... every handle counted.
  ExtremePoints extremes;       ///< Of the remeshed key.
  double key_distance = 0.0;    ///< The distance rule's bound (infinite: off).
  double max_error = 0.0;       ///< The error bound.
  /// The coverage rule's bound: the error bound, or farther where the key follows its own frame
  /// less closely (`TrackOptions::coverage_spread`).
  double coverage_bound = 0.0;
  double uncovered_patch = 0.0;  ///< The largest patch the key leaves uncovered of its own frame.
};

/// One frame checked against the key: the frame, and after the deformation the deformed key
/// (`deformed`) with its measures; the coverage of the frame by the deformed key is measured when
/// a rule first asks for it.
class FrameCheck {
 public:
  FrameCheck(const KeyFacts& key_facts, const TrackOptions& track_options, const Mesh& checked)
      : key(key_facts), options(track_options), frame(checked) {}
  const KeyFacts& key;
  const TrackOptions& options;
  const Mesh& frame;
  // After the deformation.
  const std::vector<Vec3>* deformed = nullptr;
  DistanceStats error;       ///< The deformed key's distances to the frame.
  std::size_t outliers = 0;  ///< Its vertices farther than the bound.
  double moved = 0.0;        ///< The extreme points' distance sum (TrackedFrame::extreme_distance).
  std::size_t folded_faces = 0;
  /// The frame's vertices against the deformed key: a part of the frame the key does not reach
  /// (a limb the fit lost, a part that split off) leaves the key's own vertices close to the frame.
  const Coverage& coverage();
  [[nodiscard]] bool measured_coverage() const { return coverage_.has_value(); }

 private:
  std::optional<Coverage> coverage_;
};

/// A rule that can call for a new key frame. A rule may keep state over a run of frames followed
/// one after the other from the key (the topology rule counts changed frames in a row): each run
/// has its own rules.
class KeyFrameRule {
 public:
  virtual ~KeyFrameRule() = default;
  [[nodiscard]] virtual KeyRule id() const = 0;
  /// Checked before the deformation (on the frame alone), else after it.
  [[nodiscard]] virtual bool before_deformation() const { return false; }
  /// Whether `frame` must start a new group.
  virtual bool fires(FrameCheck& frame) = 0;
};

/// The rules `options` turn on, in the order they are checked: before the deformation the face
/// count's change and the topology's; after it the extreme points' distance, the fit's error and
/// the coverage. The first that fires decides.
std::vector<std::unique_ptr<KeyFrameRule>> key_frame_rules(const TrackOptions& options);

/// The first of `rules` of the given stage that fires on `frame`, or `KeyRule::none`.
KeyRule first_firing(std::vector<std::unique_ptr<KeyFrameRule>>& rules, FrameCheck& frame,
                     bool before_deformation);

}  // namespace tempomesh::track
