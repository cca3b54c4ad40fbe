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

std::vector<Vec3> KeyFrameDeformer::deform(const Mesh& target, const TriangleBvh& target_bvh,
                                           DeformReport* report) {
  const auto start = std::chrono::steady_clock::now();
  Impl& d = *impl_;
  if (target.faces.empty()) throw MeshError("deform: the target frame is empty");
  const std::vector<Vec3> target_normals = face_normals(target);
  const CorrespondOptions co = d.pair_options();
  const std::size_t n = d.key.positions.size(), m = d.g.size();
  DeformReport rep;
  std::vector<Vec3> x(n), nx(n);
  Correspondences pairs;
  // Each point's nearest face of the last round on this target, which bounds its next search.
  std::vector<std::uint32_t> nearest_faces;
  auto pair_up = [&](const std::vector<Vec3>& at,
                     const std::vector<Vec3>& normals) -> const Correspondences& {
    pairs = correspond(at, normals, target, target_bvh, target_normals, co, &nearest_faces);
    rep.pairs = pairs.size();
    rep.rejected = pairs.rejected_distance + pairs.rejected_normal + pairs.rejected_claim;
    return pairs;
  };
  // Reverse pairs: target vertices to their nearest deformed key vertex. They
  // hold the key where closest points alone let it slide along the surface
  // (a limb moving along its own axis), since the target's ends must be covered.
  const std::vector<Vec3> target_vertex_normals =
      d.o.reverse_pairs ? vertex_normals(target) : std::vector<Vec3>{};
  std::vector<std::uint32_t> reverse_from;
  {
    const std::size_t want =
        std::max<std::size_t>(1, (d.o.max_pairs > 0 ? std::min(n, d.o.max_pairs) : n) / 2);
    const std::size_t step = std::max<std::size_t>(1, target.positions.size() / want);
    for (std::size_t i = 0; i < target.positions.size(); i += step)
      reverse_from.push_back(static_cast<std::uint32_t>(i));
  }
  // Graph rounds pair a spread subset of the key's vertices when it has more than `max_pairs`.
  std::vector<std::uint32_t> sample;
  if (d.o.max_pairs > 0 && n > d.o.max_pairs) {
    const double stride = static_cast<double>(n) / static_cast<double>(d.o.max_pairs);
    for (std::size_t i = 0; i < d.o.max_pairs; ++i)
      sample.push_back(static_cast<std::uint32_t>(
          std::min<double>(static_cast<double>(n - 1), static_cast<double>(i) * stride)));
  }
  std::vector<Vec3> xs(sample.size()), nxs(sample.size());
  const std::size_t paired = sample.empty() ? n : sample.size();  // the data term's weight
  // `from` holds the key's vertices, or those of `subset` (their indices into the key).
  auto add_reverse_pairs = [&](const std::vector<Vec3>& from, const std::vector<std::uint32_t>* subset) {
    const PointTree tree(from);
    const double cos_max = std::cos(co.max_normal_angle * M_PI / 180.0);
    std::vector<std::uint32_t> nearest(reverse_from.size());
    std::vector<double> dist(reverse_from.size());
    parallel_for(reverse_from.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const PointTree::Nearest near = tree.nearest(target.positions[reverse_from[i]]);
        nearest[i] = static_cast<std::uint32_t>(near.index);
        dist[i] = std::sqrt(near.squared_distance);
      }
    });
    for (std::size_t i = 0; i < reverse_from.size(); ++i) {
      const std::uint32_t tv = reverse_from[i], v = subset ? (*subset)[nearest[i]] : nearest[i];
      if (co.max_distance > 0 && dist[i] > co.max_distance) continue;
      if (target_vertex_normals[tv].dot(nx[v]) < cos_max) continue;
      pairs.source.push_back(v);
      pairs.target.push_back(target.positions[tv]);
      pairs.normal.push_back(target_vertex_normals[tv]);
      pairs.weight.push_back(co.sigma > 0 ? std::exp(-dist[i] * dist[i] / (2 * co.sigma * co.sigma)) : 1.0);
    }
  };
  std::size_t node_edges = 0;
  for (const auto& l : d.neighbours) node_edges += l.size();
  // Warm-started (the graph already fits the previous frame): first the whole
  // key moves rigidly onto the frame (trimmed ICP: the body's walk and turn,
  // which closest points alone recover slowly along the surface), then the
  // last, softest level only.
  if (d.warm && d.o.predict && d.prev_t.size() == m) {
    // Constant velocity: the nodes carry on as they moved from the frame before.
    for (std::size_t j = 0; j < m; ++j) {
      const Vec3 step_t = d.t[j] - d.prev_t[j];
      d.prev_t[j] = d.t[j];
      d.t[j] += step_t;
    }
  } else {
    d.prev_t = d.t;
  }
  if (d.warm && d.o.rigid_prefit > 0) {
    x = d.positions();
    const std::size_t step = std::max<std::size_t>(1, n / 3000);
    std::vector<Vec3> from;
    for (std::size_t v = 0; v < n; v += step) from.push_back(x[v]);
    const Similarity q = refine_icp(from, target_bvh, Similarity{}, d.o.rigid_prefit, false, d.spacing);
    for (std::size_t j = 0; j < m; ++j) {
      d.R[j] = q.rotation * d.R[j];
      d.t[j] = q.apply(d.g[j] + d.t[j]) - d.g[j];
    }
  }
  const std::size_t first_level = d.warm && !d.o.stiffness.empty() ? d.o.stiffness.size() - 1 : 0;
  // Landmarks (cold starts only): first they alone pull the graph, through the
  // stiff levels (the pose may be too far for closest points), then they join
  // the closest-point pairs in all levels but the last (they are approximate).
  const bool landmarks = !d.warm && !d.landmark_vertex.empty();
  const std::size_t levels = d.o.stiffness.size();
  const std::size_t landmark_levels = landmarks ? std::max<std::size_t>(1, levels - 1) : 0;
  auto add_landmarks = [&] {
    const double w = static_cast<double>(paired) / static_cast<double>(d.landmark_vertex.size());
    for (std::size_t i = 0; i < d.landmark_vertex.size(); ++i) {
      pairs.source.push_back(d.landmark_vertex[i]);
      pairs.target.push_back(d.landmark_target[i]);
      pairs.normal.push_back(Vec3::Zero());  // point to point
      pairs.weight.push_back(w);
    }
  };
  d.warm = true;
  for (std::size_t step = 0; step < levels + landmark_levels; ++step) {
    // Landmark-only steps first (step < landmark_levels), then the regular levels.
    const bool only_landmarks = step < landmark_levels;
    const std::size_t level = only_landmarks ? step : step - landmark_levels;
    if (level < first_level) continue;
    // The regulariser scaled to the data term: per node edge as much as per pair.
    const double lambda = d.o.stiffness[level] * static_cast<double>(paired) /
                          static_cast<double>(std::max<std::size_t>(1, node_edges));
    bool converged = false;
    double damping = 1e-4;
    // The normal matrix is rebuilt and factorised every few rounds only (and
    // whenever a step with the old one fails to lower the energy).
    const int refactor_every = std::max(1, d.o.refactor_every);
    for (int it = 0; it < d.o.iterations; ++it) {
      ++rep.iterations;
      x = d.positions();
      parallel_for(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) nx[v] = d.deformed_normal(static_cast<std::uint32_t>(v));
      });
      if (only_landmarks) {
        pairs = Correspondences{};
      } else if (sample.empty()) {
        pair_up(x, nx);
        if (d.o.reverse_pairs) add_reverse_pairs(x, nullptr);
      } else {
        for (std::size_t i = 0; i < sample.size(); ++i) {
          xs[i] = x[sample[i]];
          nxs[i] = nx[sample[i]];
        }
        pair_up(xs, nxs);
        for (std::uint32_t& v : pairs.source) v = sample[v];
        if (d.o.reverse_pairs) add_reverse_pairs(xs, &sample);
      }
      if (landmarks && level + 1 < levels) add_landmarks();
      const double moved = d.gauss_newton_step(pairs, lambda, damping, it % refactor_every == 0);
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
  rep.folded_faces = d.fine_fit(graph, x, nx, pair_up);
  // Report: the fit of the final positions to their pairs.
  pair_up(x, nx);
  double sq = 0.0;
  for (std::size_t i = 0; i < pairs.size(); ++i) sq += (x[pairs.source[i]] - pairs.target[i]).squaredNorm();
  rep.fit_rms = pairs.size() ? std::sqrt(sq / static_cast<double>(pairs.size())) : 0.0;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report) *report = rep;
  return x;
}

}  // namespace tempomesh
