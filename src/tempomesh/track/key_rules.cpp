#include "tempomesh/track/detail/key_rules.h"

#include "tempomesh/core/geometry.h"

#include <algorithm>
#include <cmath>

namespace tempomesh::track {

Coverage measure_coverage(const Mesh& frame, const TriangleBvh& surface, double max_error) {
  return measure_coverage(frame, cloud_to_mesh(frame.positions, surface).distances, max_error);
}

Coverage measure_coverage(const Mesh& frame, const std::vector<double>& dist, double max_error) {
  std::vector<bool> far(dist.size());
  Coverage c;
  for (std::size_t v = 0; v < dist.size(); ++v) {
    far[v] = std::abs(dist[v]) > max_error;
    c.vertices += far[v];
  }
  const double area = surface_area(frame);
  if (c.vertices && area > 0) c.patch_share = largest_marked_patch(frame, far).area / area;
  return c;
}

const Coverage& FrameCheck::coverage() {
  if (!coverage_) {
    Mesh deformed_key;
    deformed_key.positions = *deformed;
    deformed_key.faces = key.key->faces;
    const TriangleBvh back(deformed_key, /*signs=*/false);
    coverage_ = measure_coverage(frame, back, key.coverage_bound);
  }
  return *coverage_;
}

namespace {

/// The paper's face-count rule: the frame's face count differs from the key's input's by more
/// than `key_face_delta`.
class FaceDeltaRule : public KeyFrameRule {
 public:
  [[nodiscard]] KeyRule id() const override { return KeyRule::face_delta; }
  [[nodiscard]] bool before_deformation() const override { return true; }
  bool fires(FrameCheck& f) override {
    const std::size_t faces = f.frame.faces.size(), key = f.key.input_faces;
    return (faces > key ? faces - key : key - faces) > *f.options.key_face_delta;
  }
};

/// The topology (parts, genus, boundary loops) differs from the key's for `topology_frames`
/// frames in a row.
class TopologyRule : public KeyFrameRule {
 public:
  [[nodiscard]] KeyRule id() const override { return KeyRule::topology; }
  [[nodiscard]] bool before_deformation() const override { return true; }
  bool fires(FrameCheck& f) override {
    // Measuring the handles' loops costs some 10 times more: only when a handle came or went.
    TopologySignatureOptions every = f.options.topology;
    every.min_handle_loop = 0;
    const bool same = topology_signature(f.frame, every) == f.key.handles ||
                      topology_signature(f.frame, f.options.topology) == f.key.topology;
    changed_ = same ? 0 : changed_ + 1;
    return changed_ >= std::max(1, f.options.topology_frames);
  }

 private:
  int changed_ = 0;  // frames in a row whose topology differs from the key's
};

/// The paper's distance rule: the key's six extreme points, deformed, are farther in sum than
/// `key_distance` from the frame's own extent along their axes.
class DistanceRule : public KeyFrameRule {
 public:
  [[nodiscard]] KeyRule id() const override { return KeyRule::distance; }
  bool fires(FrameCheck& f) override { return f.moved > f.key.key_distance; }
};

/// The deformed key misses the frame: its mean distance beyond the bound, faces folded, more
/// than `max_error_share` of its vertices beyond the bound (a lost track, everywhere or in one
/// place), or its 99.9th percentile beyond `lost_part_bounds` bounds (a small part far off).
class ErrorRule : public KeyFrameRule {
 public:
  [[nodiscard]] KeyRule id() const override { return KeyRule::error; }
  bool fires(FrameCheck& f) override {
    return f.error.mean_abs > f.key.max_error || f.folded_faces > 0 ||
           (f.options.lost_part_bounds > 0 &&
            f.error.p999_abs > f.options.lost_part_bounds * f.key.max_error) ||
           static_cast<double>(f.outliers) >
               f.options.max_error_share * static_cast<double>(f.deformed->size());
  }
};

/// A part of the frame the deformed key does not reach: the frame's vertices beyond the bound form
/// a patch larger than what the key left uncovered of its own frame, by `max_error_share`.
class CoverageRule : public KeyFrameRule {
 public:
  [[nodiscard]] KeyRule id() const override { return KeyRule::coverage; }
  bool fires(FrameCheck& f) override {
    return f.coverage().patch_share > f.key.uncovered_patch + f.options.max_error_share;
  }
};

}  // namespace

std::vector<std::unique_ptr<KeyFrameRule>> key_frame_rules(const TrackOptions& o) {
  std::vector<std::unique_ptr<KeyFrameRule>> rules;
  if (o.key_face_delta) rules.push_back(std::make_unique<FaceDeltaRule>());
  if (o.key_topology) rules.push_back(std::make_unique<TopologyRule>());
  if (o.key_distance) rules.push_back(std::make_unique<DistanceRule>());
  rules.push_back(std::make_unique<ErrorRule>());
  rules.push_back(std::make_unique<CoverageRule>());
  return rules;
}

KeyRule first_firing(std::vector<std::unique_ptr<KeyFrameRule>>& rules, FrameCheck& frame,
                     bool before_deformation) {
  for (const auto& rule : rules)
    if (rule->before_deformation() == before_deformation && rule->fires(frame)) return rule->id();
  return KeyRule::none;
}

}  // namespace tempomesh::track
