#include "tempomesh/track/track.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/track/detail/key_rules.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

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
  // The current key frame, as the rules see it (track/detail/key_rules.h).
  std::size_t key_index = 0;
  Mesh key;  // remeshed: the group's connectivity and UVs
  track::KeyFacts facts;
  /// A run of frames deformed from the key one after the other (forwards or backwards): the
  /// key's deformer, warm from the frame before, and the rules, which may count frames in a row.
  /// The two runs of a centred group are apart, and run side by side.
  struct Chain {
    std::unique_ptr<KeyFrameDeformer> deformer;
    std::vector<std::unique_ptr<track::KeyFrameRule>> rules;
  };
  Chain chain;  // the key's forward run

  [[nodiscard]] Chain new_chain() const {
    return Chain{std::make_unique<KeyFrameDeformer>(key, o.deform), track::key_frame_rules(o)};
  }

  [[nodiscard]] TopologySignatureOptions every_handle() const {
    TopologySignatureOptions every = o.topology;
    every.min_handle_loop = 0;
    return every;
  }

  TrackedFrame make_key(const std::shared_ptr<const Mesh>& input, std::size_t index, KeyRule rule) {
    const Mesh& frame = *input;
    TrackedFrame out;
    out.frame = index;
    out.input = input;
    out.remeshed = true;
    out.remeshed_index = index;
    const auto start = std::chrono::steady_clock::now();
    RemeshResult r = remesh(frame, o.remesh);
    out.remesh_seconds = r.report.seconds;
    key = std::move(r.mesh);
    key_index = index;
    facts.key = &key;
    facts.input_faces = frame.faces.size();
    if (o.key_topology) {
      facts.topology = topology_signature(frame, o.topology);
      facts.handles = topology_signature(frame, every_handle());
    }
    facts.extremes = extreme_points(key);
    const BoundingBox box = bounding_box(frame);
    const double diag = (box.max - box.min).norm();
    if (!o.key_distance) {
      facts.key_distance = std::numeric_limits<double>::infinity();
    } else if (*o.key_distance > 0) {
      facts.key_distance = *o.key_distance;
    } else {
      const std::string units = guess_units(diag);
      facts.key_distance = units == "mm" ? 200.0 : units == "cm" ? 20.0 : units == "m" ? 0.2 : 0.1 * diag;
    }
    facts.max_error = o.max_error > 0 ? o.max_error : std::max(0.002 * diag, 0.2 * edge_stats(key).mean);
    chain = new_chain();
    out.mesh = key;
    out.key = true;
    out.rule = rule;
    out.key_index = index;
    const TriangleBvh bvh(frame, /*signs=*/false);
    const DistanceStats s = cloud_to_mesh(key.positions, bvh).stats;
    out.error = s.mean_abs;
    out.error_p999 = s.p999_abs;
    out.error_max = s.max_abs;
    // What the key itself leaves uncovered of its frame (debris the remesher
    // dropped, detail finer than its triangles): the coverage rule's baseline.
    const TriangleBvh key_bvh(key, /*signs=*/false);
    // How closely the key follows its own frame: a coarse key's chords leave the frame's
    // vertices on a curved limb farther off than the error bound, more or fewer of them as the
    // two triangulations fall.
    const std::vector<double> own = cloud_to_mesh(frame.positions, key_bvh).distances;
    facts.coverage_bound = std::max(facts.max_error, o.coverage_spread * percentile_abs(own, 0.99));
    const track::Coverage c = track::measure_coverage(frame, own, facts.coverage_bound);
    facts.uncovered_patch = c.patch_share;
    out.uncovered = c.vertices;
    out.uncovered_patch = c.patch_share;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  }

  /// The key deformed onto `frame`, measured; `rule` set when a rule calls for a new key
  /// (`deformed` false when it fired before the deformation).
  struct Followed {
    TrackedFrame t;
    bool deformed = false;
  };
  Followed follow(Chain& run, const std::shared_ptr<const Mesh>& input, std::size_t index) const {
    const Mesh& frame = *input;
    const auto start = std::chrono::steady_clock::now();
    Followed r;
    TrackedFrame& out = r.t;
    out.frame = index;
    out.input = input;
    track::FrameCheck check(facts, o, frame);
    out.rule = track::first_firing(run.rules, check, /*before_deformation=*/true);
    if (out.rule != KeyRule::none) return r;
    r.deformed = true;
    out.frame_bvh = std::make_shared<const TriangleBvh>(frame, /*signs=*/false);
    const TriangleBvh& bvh = *out.frame_bvh;
    std::vector<Vec3> x = run.deformer->deform(frame, bvh, &out.deform);
    const CloudToMesh c2m = cloud_to_mesh(x, bvh);
    check.deformed = &x;
    check.error = c2m.stats;
    for (double dist : c2m.distances) check.outliers += std::abs(dist) > facts.max_error;
    check.folded_faces = out.deform.folded_faces;
    // The key's six extreme vertices, carried along by the deformation, against this frame's own
    // extent along the same six directions (the key's axes, turned as the body turned): apart once
    // the frame's shape has changed, whatever its motion. Measured along each direction (support
    // values), so that two far-apart points tying for an extreme do not make it jump.
    const Similarity turn = fit_similarity(key.positions, x, {}, false);
    const Eigen::Matrix3d axes = turn.rotation * facts.extremes.axes;
    const ExtremePoints ep = extreme_points(frame, axes);
    for (std::size_t i = 0; i < 6; ++i) {
      const Vec3 dir = axes.col(static_cast<Eigen::Index>(i / 2));
      check.moved += std::abs(dir.dot(ep.point[i] - x[facts.extremes.vertex[i]]));
    }
    out.rule = track::first_firing(run.rules, check, /*before_deformation=*/false);
    if (check.measured_coverage()) {
      out.uncovered = check.coverage().vertices;
      out.uncovered_patch = check.coverage().patch_share;
    }
    out.mesh = key;
    out.mesh.positions = std::move(x);
    out.key_index = key_index;
    out.remeshed_index = key_index;
    out.extreme_distance = check.moved;
    out.deform_error = check.error.mean_abs;
    out.error = check.error.mean_abs;
    out.error_p999 = check.error.p999_abs;
    out.error_max = check.error.max_abs;
    out.error_outliers = check.outliers;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

  /// `KeyPlacement::first`: the frame tracked, or a new key.
  TrackedFrame push_first(const std::shared_ptr<const Mesh>& frame, std::size_t index) {
    if (index == 0) return make_key(frame, index, KeyRule::first);
    if (index - key_index >= static_cast<std::size_t>(o.key_interval))
      return make_key(frame, index, KeyRule::interval);  // (the topology count starts again)
    Followed r = follow(chain, frame, index);
    if (r.t.rule == KeyRule::none) return std::move(r.t);
    TrackedFrame k = make_key(frame, index, r.t.rule);
    if (r.deformed) {
      k.extreme_distance = r.t.extreme_distance;
      k.deform = r.t.deform;
      k.deform_error = r.t.deform_error;
      k.error_outliers = r.t.error_outliers;
      k.uncovered = r.t.uncovered;
      k.uncovered_patch = r.t.uncovered_patch;
    }
    return k;
  }

  // `KeyPlacement::centre`: the frames held, from frame `held_first` on, and why the next
  // group starts.
  std::deque<std::shared_ptr<const Mesh>> held;
  std::size_t held_first = 0;
  KeyRule next_rule = KeyRule::first;

  /// Tracks the first `key_interval` frames held (or all): one group, or more when a rule
  /// fires; the frames after the point where the forward deformation was lost stay held.
  std::vector<TrackedFrame> next_group() {
    const std::size_t n = std::min(held.size(), static_cast<std::size_t>(o.key_interval));
    std::vector<TrackedFrame> out;
    std::size_t end = 0;
    KeyRule end_rule = KeyRule::none;
    centred_group(0, n, next_rule, out, end, end_rule);
    held.erase(held.begin(), held.begin() + static_cast<std::ptrdiff_t>(end));
    held_first += end;
    next_rule = end_rule;
    return out;
  }

  /// Held frames [a, b) as one group around its middle frame, or more groups when a rule
  /// fires: appends frames [a, end) to `out`, in order, and says why frame `end` starts a group.
  void centred_group(std::size_t a, std::size_t b, KeyRule rule, std::vector<TrackedFrame>& out,
                     std::size_t& end, KeyRule& end_rule) {
    const std::size_t p = a + (b - a - 1) / 2;
    TrackedFrame centre = make_key(held[p], held_first + p, rule);
    centre.key = false;
    centre.rule = KeyRule::none;
    std::vector<TrackedFrame> forward, backward;
    // Backwards from the key at rest, on a deformer of its own (the same start as the
    // forward run's), beside the forward run: the two depend on the key alone.
    std::size_t start = a;
    KeyRule start_rule = rule;
    auto run_backward = [&, this] {
      Chain back = new_chain();
      for (std::size_t f = p; f-- > a;) {
        Followed r = follow(back, held[f], held_first + f);
        if (r.t.rule != KeyRule::none) {
          start = f + 1;
          start_rule = r.t.rule;
          break;
        }
        backward.push_back(std::move(r.t));
      }
    };
    std::optional<BackgroundTask> backward_run;
    if (p > a) backward_run.emplace(run_backward);
    end = b;
    end_rule = KeyRule::interval;
    for (std::size_t f = p + 1; f < b; ++f) {
      Followed r = follow(chain, held[f], held_first + f);
      if (r.t.rule != KeyRule::none) {
        end = f;
        end_rule = r.t.rule;
        break;
      }
      forward.push_back(std::move(r.t));
    }
    if (backward_run) backward_run->wait();
    // The frames before the ones this group reached backwards: groups of their own, first.
    KeyRule why = rule;
    for (std::size_t s = a; s < start;) {
      std::size_t e = 0;
      KeyRule then = KeyRule::none;
      centred_group(s, start, why, out, e, then);
      s = e;
      why = then;
    }
    const std::size_t first = out.size();
    for (auto it = backward.rbegin(); it != backward.rend(); ++it) out.push_back(std::move(*it));
    out.push_back(std::move(centre));
    for (TrackedFrame& t : forward) out.push_back(std::move(t));
    out[first].key = true;
    out[first].rule = start_rule;
    for (std::size_t i = first; i < out.size(); ++i) {
      out[i].key_index = held_first + start;
      out[i].remeshed_index = held_first + p;
    }
  }
};

Tracker::Tracker(const TrackOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.key_interval < 1) throw MeshError("track: the key interval must be at least 1");
  impl_->o = options;
}

Tracker::~Tracker() = default;

std::vector<TrackedFrame> Tracker::push(std::shared_ptr<const Mesh> frame) {
  Impl& d = *impl_;
  if (!frame || frame->empty()) throw MeshError("track: empty frame");
  // A sequence keeps one unit: a frame 10x larger or smaller than the one
  // before (millimetres to metres) once encoded, exit 0, 5 % of the diagonal off.
  const double diagonal = bounding_box(*frame).diagonal();
  if (d.count > 0 && d.last_diagonal > 0 &&
      (diagonal > kMaxScaleJump * d.last_diagonal || diagonal * kMaxScaleJump < d.last_diagonal))
    throw MeshError(
        fmt::format("track: this frame's bounding box diagonal ({:.4g}) is {:.3g} times the previous "
                    "frame's ({:.4g}): did the units change? A sequence keeps one unit",
                    diagonal, diagonal / d.last_diagonal, d.last_diagonal));
  d.last_diagonal = diagonal;
  const std::size_t index = d.count++;
  std::vector<TrackedFrame> out;
  if (d.o.key_placement == KeyPlacement::first) {
    out.push_back(d.push_first(frame, index));
    return out;
  }
  d.held.push_back(std::move(frame));
  if (d.held.size() >= static_cast<std::size_t>(d.o.key_interval)) out = d.next_group();
  return out;
}

std::vector<TrackedFrame> Tracker::finish() {
  Impl& d = *impl_;
  std::vector<TrackedFrame> out;
  while (!d.held.empty()) {
    std::vector<TrackedFrame> g = d.next_group();
    for (TrackedFrame& t : g) out.push_back(std::move(t));
  }
  return out;
}

}  // namespace tempomesh
