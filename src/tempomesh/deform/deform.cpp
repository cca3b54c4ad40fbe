#include "tempomesh/deform/deform.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/deform/detail/deformer.h"
#include "tempomesh/spatial/point_tree.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace tempomesh {

KeyFrameDeformer::KeyFrameDeformer(const Mesh& key, const DeformOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
  impl_->key.positions = key.positions;
  impl_->key.faces = key.faces;
  impl_->build();
}

KeyFrameDeformer::~KeyFrameDeformer() = default;

std::size_t KeyFrameDeformer::node_count() const { return impl_->g.size(); }
double KeyFrameDeformer::node_spacing() const { return impl_->spacing; }
std::vector<Vec3> KeyFrameDeformer::graph_positions() const { return impl_->positions(); }

void KeyFrameDeformer::set_transform(const Similarity& s) {
  Impl& d = *impl_;
  d.warm = false;  // a new start: the full stiffness schedule again
  d.prev_t.clear();
  d.base_scale = s.scale;
  for (std::size_t j = 0; j < d.g.size(); ++j) {
    d.R[j] = s.scale * s.rotation;
    d.scale[j] = s.scale;
    d.t[j] = s.apply(d.g[j]) - d.g[j];
  }
}

void KeyFrameDeformer::set_landmarks(const std::vector<std::uint32_t>& key_vertices,
                                     const std::vector<Vec3>& targets) {
  Impl& d = *impl_;
  if (key_vertices.size() != targets.size())
    throw MeshError("deform: landmark vertices and targets differ in number");
  for (std::uint32_t v : key_vertices)
    if (v >= d.key.positions.size()) throw MeshError("deform: a landmark vertex is out of range");
  d.landmark_vertex = key_vertices;
  d.landmark_target = targets;
}

namespace {

/// A target's pairs for the graph rounds: closest points from the deformed key (a spread subset
/// of its vertices when it has more than `max_pairs`), reverse pairs from the target's vertices
/// to their nearest deformed key vertex, and landmarks.
class Pairing {
 public:
  Pairing(const DeformOptions& o, const CorrespondOptions& co, std::size_t n, const Mesh& target,
          const TriangleBvh& bvh, DeformReport& rep)
      : o_(o), co_(co), target_(target), bvh_(bvh), normals_(face_normals(target)), rep_(rep) {
    // Reverse pairs hold the key where closest points alone let it slide along the surface (a
    // limb moving along its own axis), since the target's ends must be covered.
    if (o.reverse_pairs) vertex_normals_ = vertex_normals(target);
    const std::size_t want = std::max<std::size_t>(1, (o.max_pairs > 0 ? std::min(n, o.max_pairs) : n) / 2);
    const std::size_t step = std::max<std::size_t>(1, target.positions.size() / want);
    for (std::size_t i = 0; i < target.positions.size(); i += step)
      reverse_from_.push_back(static_cast<std::uint32_t>(i));
    if (o.max_pairs > 0 && n > o.max_pairs) {
      const double stride = static_cast<double>(n) / static_cast<double>(o.max_pairs);
      for (std::size_t i = 0; i < o.max_pairs; ++i)
        sample_.push_back(static_cast<std::uint32_t>(
            std::min<double>(static_cast<double>(n - 1), static_cast<double>(i) * stride)));
    }
    xs_.resize(sample_.size());
    nxs_.resize(sample_.size());
    paired_ = sample_.empty() ? n : sample_.size();
  }

  /// The data term's weight: the vertices paired.
  [[nodiscard]] std::size_t paired() const { return paired_; }
  [[nodiscard]] Correspondences& pairs() { return pairs_; }

  /// Closest-point pairs of the positions `at` (normals `normals`); each point's nearest face of
  /// the last round on this target bounds its next search.
  const Correspondences& pair_up(const std::vector<Vec3>& at, const std::vector<Vec3>& normals) {
    pairs_ = correspond(at, normals, target_, bvh_, normals_, co_, &nearest_faces_);
    rep_.pairs = pairs_.size();
    rep_.rejected = pairs_.rejected_distance + pairs_.rejected_normal + pairs_.rejected_claim;
    return pairs_;
  }

  /// One graph round's pairs at the deformed key's positions `x` and normals `nx`.
  void round(const std::vector<Vec3>& x, const std::vector<Vec3>& nx) {
    if (sample_.empty()) {
      pair_up(x, nx);
      if (o_.reverse_pairs) add_reverse_pairs(x, nullptr, nx);
      return;
    }
    for (std::size_t i = 0; i < sample_.size(); ++i) {
      xs_[i] = x[sample_[i]];
      nxs_[i] = nx[sample_[i]];
    }
    pair_up(xs_, nxs_);
    for (std::uint32_t& v : pairs_.source) v = sample_[v];
    if (o_.reverse_pairs) add_reverse_pairs(xs_, &sample_, nx);
  }

  /// Landmark pairs (point to point), weighed as much in all as the data term.
  void add_landmarks(const std::vector<std::uint32_t>& vertices, const std::vector<Vec3>& targets) {
    const double w = static_cast<double>(paired_) / static_cast<double>(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      pairs_.source.push_back(vertices[i]);
      pairs_.target.push_back(targets[i]);
      pairs_.normal.push_back(Vec3::Zero());
      pairs_.weight.push_back(w);
    }
  }

 private:
  /// `from` holds the key's vertices, or those of `subset` (their indices into the key).
  void add_reverse_pairs(const std::vector<Vec3>& from, const std::vector<std::uint32_t>* subset,
                         const std::vector<Vec3>& nx) {
    const PointTree tree(from);
    const double cos_max = std::cos(co_.max_normal_angle * M_PI / 180.0);
    std::vector<std::uint32_t> nearest(reverse_from_.size());
    std::vector<double> dist(reverse_from_.size());
    parallel_for(reverse_from_.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const PointTree::Nearest near = tree.nearest(target_.positions[reverse_from_[i]]);
        nearest[i] = static_cast<std::uint32_t>(near.index);
        dist[i] = std::sqrt(near.squared_distance);
      }
    });
    for (std::size_t i = 0; i < reverse_from_.size(); ++i) {
      const std::uint32_t tv = reverse_from_[i], v = subset ? (*subset)[nearest[i]] : nearest[i];
      if (co_.max_distance > 0 && dist[i] > co_.max_distance) continue;
      if (vertex_normals_[tv].dot(nx[v]) < cos_max) continue;
      pairs_.source.push_back(v);
      pairs_.target.push_back(target_.positions[tv]);
      pairs_.normal.push_back(vertex_normals_[tv]);
      pairs_.weight.push_back(co_.sigma > 0 ? std::exp(-dist[i] * dist[i] / (2 * co_.sigma * co_.sigma))
                                            : 1.0);
    }
  }

  const DeformOptions& o_;
  const CorrespondOptions& co_;
  const Mesh& target_;
  const TriangleBvh& bvh_;
  const std::vector<Vec3> normals_;
  std::vector<Vec3> vertex_normals_;
  DeformReport& rep_;
  Correspondences pairs_;
  std::vector<std::uint32_t> nearest_faces_, reverse_from_, sample_;
  std::vector<Vec3> xs_, nxs_;
  std::size_t paired_ = 0;
};

}  // namespace

void KeyFrameDeformer::Impl::warm_start(const TriangleBvh& target_bvh) {
  const std::size_t n = key.positions.size(), m = g.size();
  if (warm && o.predict && prev_t.size() == m) {
    // Constant velocity: the nodes carry on as they moved from the frame before.
    for (std::size_t j = 0; j < m; ++j) {
      const Vec3 step_t = t[j] - prev_t[j];
      prev_t[j] = t[j];
      t[j] += step_t;
    }
  } else {
    prev_t = t;
  }
  if (!warm || o.rigid_prefit <= 0) return;
  const std::vector<Vec3> x = positions();
  const std::size_t step = std::max<std::size_t>(1, n / 3000);
  std::vector<Vec3> from;
  for (std::size_t v = 0; v < n; v += step) from.push_back(x[v]);
  const Similarity q = refine_icp(from, target_bvh, Similarity{}, o.rigid_prefit, false, spacing);
  for (std::size_t j = 0; j < m; ++j) {
    R[j] = q.rotation * R[j];
    t[j] = q.apply(g[j] + t[j]) - g[j];
  }
}

std::vector<Vec3> KeyFrameDeformer::deform(const Mesh& target, const TriangleBvh& target_bvh,
                                           DeformReport* report) {
  const auto start = std::chrono::steady_clock::now();
  Impl& d = *impl_;
  if (target.faces.empty()) throw MeshError("deform: the target frame is empty");
  const CorrespondOptions co = d.pair_options();
  const std::size_t n = d.key.positions.size();
  DeformReport rep;
  std::vector<Vec3> x(n), nx(n);
  Pairing pairing(d.o, co, n, target, target_bvh, rep);
  std::size_t node_edges = 0;
  for (const auto& l : d.neighbours) node_edges += l.size();
  // Warm-started (the graph already fits the previous frame): first the whole key moves rigidly
  // onto the frame (trimmed ICP: the body's walk and turn, which closest points alone recover
  // slowly along the surface), then the last, softest level only.
  d.warm_start(target_bvh);
  const std::size_t first_level = d.warm && !d.o.stiffness.empty() ? d.o.stiffness.size() - 1 : 0;
  // Landmarks (cold starts only): first they alone pull the graph, through the stiff levels (the
  // pose may be too far for closest points), then they join the closest-point pairs in all levels
  // but the last (they are approximate).
  const bool landmarks = !d.warm && !d.landmark_vertex.empty();
  const std::size_t levels = d.o.stiffness.size();
  const std::size_t landmark_levels = landmarks ? std::max<std::size_t>(1, levels - 1) : 0;
  d.warm = true;
  for (std::size_t step = 0; step < levels + landmark_levels; ++step) {
    // Landmark-only steps first (step < landmark_levels), then the regular levels.
    const bool only_landmarks = step < landmark_levels;
    const std::size_t level = only_landmarks ? step : step - landmark_levels;
    if (level < first_level) continue;
    // The regulariser scaled to the data term: per node edge as much as per pair.
    const double lambda = d.o.stiffness[level] * static_cast<double>(pairing.paired()) /
                          static_cast<double>(std::max<std::size_t>(1, node_edges));
    bool converged = false;
    double damping = 1e-4;
    // The normal matrix is rebuilt and factorised every few rounds only (and whenever a step with
    // the old one fails to lower the energy).
    const int refactor_every = std::max(1, d.o.refactor_every);
    for (int it = 0; it < d.o.iterations; ++it) {
      ++rep.iterations;
      x = d.positions();
      parallel_for(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) nx[v] = d.deformed_normal(static_cast<std::uint32_t>(v));
      });
      if (only_landmarks)
        pairing.pairs() = Correspondences{};
      else
        pairing.round(x, nx);
      if (landmarks && level + 1 < levels) pairing.add_landmarks(d.landmark_vertex, d.landmark_target);
      const double moved = d.gauss_newton_step(pairing.pairs(), lambda, damping, it % refactor_every == 0);
      if (moved < d.o.tolerance * d.spacing || d.last_gain < d.o.energy_tolerance) {
        converged = true;
        break;
      }
    }
    rep.converged = converged;
  }
  d.landmark_vertex.clear();  // used once
  x = d.positions();
  const std::vector<Vec3> graph = x;
  const auto pair_up = [&](const std::vector<Vec3>& at,
                           const std::vector<Vec3>& normals) -> const Correspondences& {
    return pairing.pair_up(at, normals);
  };
  rep.folded_faces = d.fine_fit(graph, x, nx, pair_up);
  // Report: the fit of the final positions to their pairs.
  const Correspondences& pairs = pairing.pair_up(x, nx);
  double sq = 0.0;
  for (std::size_t i = 0; i < pairs.size(); ++i) sq += (x[pairs.source[i]] - pairs.target[i]).squaredNorm();
  rep.fit_rms = pairs.size() ? std::sqrt(sq / static_cast<double>(pairs.size())) : 0.0;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report) *report = rep;
  return x;
}

}  // namespace tempomesh
