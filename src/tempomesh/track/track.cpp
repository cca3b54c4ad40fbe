#include "tempomesh/track/track.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/spatial/distance.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>

namespace tempomesh {

const char* key_rule_name(KeyRule r) {
  switch (r) {
    case KeyRule::first:
      return "first";
    case KeyRule::interval:
      return "interval";
    case KeyRule::distance:
      return "distance";
    case KeyRule::face_delta:
      return "face_delta";
    case KeyRule::error:
      return "error";
    case KeyRule::coverage:
      return "coverage";
    case KeyRule::topology:
      return "topology";
    default:
      return "none";
  }
}

struct Tracker::Impl {
  TrackOptions o;
  std::size_t count = 0;
  double last_diagonal = 0.0;  // of the previous frame's bounding box
  // The current key frame.
  std::size_t key_index = 0;
  Mesh key;  // remeshed: the group's connectivity and UVs
  std::size_t key_input_faces = 0;
  TopologySignature key_topology;  // of the key's input frame, small handles closed
  TopologySignature key_handles;   // ... every handle counted (cheap: most frames equal it)
  int topology_changed = 0;        // frames in a row (up to this one) whose topology differs from it
  ExtremePoints key_extremes;      // of the remeshed key: six of its vertices
  std::unique_ptr<KeyFrameDeformer> deformer;
  double key_distance = 0.0, max_error = 0.0;
  double uncovered_patch = 0.0;  // the largest such patch of the key's own frame, share of its area

  /// The frame's vertices farther than max_error from a surface: how many, and the largest
  /// connected patch of them as a share of the frame's area (a part the surface does not
  /// reach is one patch; the triangulations' differences at creases and tips are scattered).
  struct Coverage {
    std::size_t vertices = 0;
    double patch_share = 0.0;
  };
  Coverage coverage(const Mesh& frame, const TriangleBvh& surface) const {
    const std::vector<double> dist = cloud_to_mesh(frame.positions, surface).distances;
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

  [[nodiscard]] TopologySignatureOptions every_handle() const {
    TopologySignatureOptions every = o.topology;
    every.min_handle_loop = 0;
    return every;
  }

  TrackedFrame make_key(const Mesh& frame, std::size_t index, KeyRule rule) {
    TrackedFrame out;
    const auto start = std::chrono::steady_clock::now();
    RemeshResult r = remesh(frame, o.remesh);
    out.remesh_seconds = r.report.seconds;
    key = std::move(r.mesh);
    key_index = index;
    key_input_faces = frame.faces.size();
    if (o.key_topology) {
      key_topology = topology_signature(frame, o.topology);
      key_handles = topology_signature(frame, every_handle());
    }
    topology_changed = 0;
    key_extremes = extreme_points(key);
    const BoundingBox box = bounding_box(frame);
    const double diag = (box.max - box.min).norm();
    if (!o.key_distance) {
      key_distance = std::numeric_limits<double>::infinity();
    } else if (*o.key_distance > 0) {
      key_distance = *o.key_distance;
    } else {
      const std::string units = guess_units(diag);
      key_distance = units == "mm" ? 200.0 : units == "cm" ? 20.0 : units == "m" ? 0.2 : 0.1 * diag;
    }
    max_error = o.max_error > 0 ? o.max_error : std::max(0.002 * diag, 0.2 * edge_stats(key).mean);
    deformer = std::make_unique<KeyFrameDeformer>(key, o.deform);
    out.mesh = key;
    out.key = true;
    out.rule = rule;
    out.key_index = index;
    const TriangleBvh bvh(frame, /*signs=*/false);
    const DistanceStats s = cloud_to_mesh(key.positions, bvh).stats;
    out.error = s.mean_abs;
    out.error_max = s.max_abs;
    // What the key itself leaves uncovered of its frame (debris the remesher
    // dropped, detail finer than its triangles): the coverage rule's baseline.
    const TriangleBvh key_bvh(key, /*signs=*/false);
    const Coverage c = coverage(frame, key_bvh);
    uncovered_patch = c.patch_share;
    out.uncovered = c.vertices;
    out.uncovered_patch = c.patch_share;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  }
};

Tracker::Tracker(const TrackOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.key_interval < 1) throw MeshError("track: the key interval must be at least 1");
  impl_->o = options;
}

Tracker::~Tracker() = default;

TrackedFrame Tracker::push(const Mesh& frame) {
  Impl& d = *impl_;
  if (frame.empty()) throw MeshError("track: empty frame");
  // A sequence keeps one unit: a frame 10x larger or smaller than the one
  // before (millimetres to metres) once encoded, exit 0, 5 % of the diagonal off.
  const double diagonal = bounding_box(frame).diagonal();
  if (d.count > 0 && d.last_diagonal > 0 &&
      (diagonal > kMaxScaleJump * d.last_diagonal || diagonal * kMaxScaleJump < d.last_diagonal))
    throw MeshError(
        fmt::format("track: this frame's bounding box diagonal ({:.4g}) is {:.3g} times the previous "
                    "frame's ({:.4g}): did the units change? A sequence keeps one unit",
                    diagonal, diagonal / d.last_diagonal, d.last_diagonal));
  d.last_diagonal = diagonal;
  const std::size_t index = d.count++;
  if (index == 0) return d.make_key(frame, index, KeyRule::first);
  const auto start = std::chrono::steady_clock::now();
  const std::size_t faces = frame.faces.size();
  const std::size_t delta = faces > d.key_input_faces ? faces - d.key_input_faces : d.key_input_faces - faces;
  KeyRule rule = KeyRule::none;
  const bool interval = index - d.key_index >= static_cast<std::size_t>(d.o.key_interval);
  if (d.o.key_topology && !interval) {  // (a key frame by the interval starts the count again)
    // Measuring the handles' loops costs some 10 times more: only when a handle came or went.
    const bool same = topology_signature(frame, d.every_handle()) == d.key_handles ||
                      topology_signature(frame, d.o.topology) == d.key_topology;
    d.topology_changed = same ? 0 : d.topology_changed + 1;
  }
  if (interval)
    rule = KeyRule::interval;
  else if (d.o.key_face_delta && delta > *d.o.key_face_delta)
    rule = KeyRule::face_delta;
  else if (d.o.key_topology && d.topology_changed >= std::max(1, d.o.topology_frames))
    rule = KeyRule::topology;
  if (rule != KeyRule::none) return d.make_key(frame, index, rule);
  TrackedFrame out;
  out.frame_bvh = std::make_shared<const TriangleBvh>(frame, /*signs=*/false);
  const TriangleBvh& bvh = *out.frame_bvh;
  std::vector<Vec3> x = d.deformer->deform(frame, bvh, &out.deform);
  const CloudToMesh c2m = cloud_to_mesh(x, bvh);
  const DistanceStats& s = c2m.stats;
  std::size_t outliers = 0;
  for (double dist : c2m.distances) outliers += std::abs(dist) > d.max_error;
  // The key's six extreme vertices, carried along by the deformation, against
  // this frame's own extent along the same six directions (the key's axes,
  // turned as the body turned): apart once the frame's shape has changed,
  // whatever its motion. Measured along each direction (support values), so
  // that two far-apart points tying for an extreme do not make it jump.
  const Similarity turn = fit_similarity(d.key.positions, x, {}, false);
  const Eigen::Matrix3d axes = turn.rotation * d.key_extremes.axes;
  const ExtremePoints ep = extreme_points(frame, axes);
  double moved = 0.0;
  for (std::size_t i = 0; i < 6; ++i) {
    const Vec3 dir = axes.col(static_cast<Eigen::Index>(i / 2));
    moved += std::abs(dir.dot(ep.point[i] - x[d.key_extremes.vertex[i]]));
  }
  // Coverage, the other way round: the frame's vertices against the deformed
  // key. A part of the frame the key does not reach (a limb the fit lost, a
  // part that split off) leaves the key's own vertices close to the frame.
  Impl::Coverage cover;
  if (moved <= d.key_distance) {
    Mesh deformed;
    deformed.positions = x;
    deformed.faces = d.key.faces;
    const TriangleBvh back(deformed, /*signs=*/false);
    cover = d.coverage(frame, back);
  }
  const std::size_t uncovered = cover.vertices;
  if (moved > d.key_distance)
    rule = KeyRule::distance;
  else if (s.mean_abs > d.max_error || out.deform.folded_faces > 0 ||
           static_cast<double>(outliers) > d.o.max_error_share * static_cast<double>(x.size()))
    rule = KeyRule::error;  // a lost track, everywhere or in one place
  else if (cover.patch_share > d.uncovered_patch + d.o.max_error_share)
    rule = KeyRule::coverage;  // a part of the frame the key does not reach
  if (rule != KeyRule::none) {
    TrackedFrame key = d.make_key(frame, index, rule);
    key.extreme_distance = moved;
    key.deform = out.deform;
    key.deform_error = s.mean_abs;
    key.error_outliers = outliers;
    key.uncovered = uncovered;
    key.uncovered_patch = cover.patch_share;
    return key;
  }
  out.mesh = d.key;
  out.mesh.positions = std::move(x);
  out.key_index = d.key_index;
  out.extreme_distance = moved;
  out.deform_error = s.mean_abs;
  out.error = s.mean_abs;
  out.error_max = s.max_abs;
  out.error_outliers = outliers;
  out.uncovered = uncovered;
  out.uncovered_patch = cover.patch_share;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace tempomesh
