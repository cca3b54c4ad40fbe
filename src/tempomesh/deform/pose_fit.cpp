#include "tempomesh/deform/pose_fit.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/spatial/distance.h"

#include <chrono>
#include <cmath>
#include <limits>

namespace tempomesh {
namespace {

/// Geodesic node spacing giving about `nodes` nodes on `mesh` (farthest-point
/// sampling at spacing s covers about 1.2 s^2 of area per node), but not under
/// `min_edges` mean edge lengths (a node per vertex or two only lets the key slide).
double spacing_for(const Mesh& mesh, std::size_t nodes, double min_edges) {
  const double s =
      std::sqrt(surface_area(mesh) / (1.2 * static_cast<double>(std::max<std::size_t>(1, nodes))));
  return std::max(s, min_edges * edge_stats(mesh).mean);
}

}  // namespace

PoseFit fit_pose(const Mesh& key, const Mesh& target, const PoseFitOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (key.faces.empty() || target.faces.empty()) throw MeshError("pose fit: empty mesh");
  const GeodesicLandmarks a = geodesic_extremities(key, options.key_landmarks);
  const GeodesicLandmarks b = geodesic_extremities(target, options.target_landmarks);
  if (a.vertex.size() < 3 || b.vertex.size() < a.vertex.size())
    throw MeshError("pose fit: too few vertices for the landmarks");
  const std::vector<LandmarkMatch> matches =
      match_landmarks(a, b, std::max<std::size_t>(1, options.candidates));
  const TriangleBvh target_bvh(target);
  // Coarse: landmarks alone through the stiff levels, then closest and reverse
  // pairs down to a soft level.
  // Fine: a denser graph on the coarse result, at a soft level only (the coarse
  // fit ended softer still; 0.1 first, as before issue 17, bought nothing).
  DeformOptions fine;
  fine.node_spacing = spacing_for(key, options.fine_nodes, 2.0);
  fine.stiffness = {0.01};
  fine.reverse_pairs = true;
  fine.iterations = options.fine_rounds;
  fine.max_pairs = options.fine_pairs;
  fine.fine_iterations = options.vertex_rounds;
  DeformOptions coarse;
  coarse.node_spacing = spacing_for(key, options.coarse_nodes, 4.0);
  coarse.stiffness = {10.0, 1.0, 0.1, 0.01, 0.001};
  coarse.energy_tolerance = 1e-4;
  coarse.iterations = options.coarse_rounds;
  coarse.max_pairs = options.coarse_pairs;
  coarse.refactor_every = 1;
  coarse.fine_iterations = 0;   // the fine graph starts from the coarse graph's shape
  coarse.reverse_pairs = true;  // they make the key cover the target (a tail left on the body otherwise)
  // Each matching's coarse fit; the closest to the target (symmetric mean
  // distance) is refined. The coarse fit already tells a mirror image from the
  // right matching (TOSCA cat0_5k -> cat6_5k: 0.41 against 0.35).
  auto symmetric_distance = [&](const Mesh& fitted) {
    const TriangleBvh fitted_bvh(fitted, /*signs=*/false);
    return 0.5 * (cloud_to_mesh(fitted.positions, target_bvh).stats.mean_abs +
                  cloud_to_mesh(target.positions, fitted_bvh).stats.mean_abs);
  };
  // The matchings' coarse fits run side by side (each is a chain of small
  // serial solves); the results do not depend on the thread count.
  struct Coarse {
    std::vector<Vec3> positions;
    DeformReport report;
    double distance = 0.0;
  };
  std::vector<Coarse> fits(matches.size());
  parallel_for(
      matches.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t c = begin; c < end; ++c) {
          const LandmarkMatch& m = matches[c];
          std::vector<Vec3> from, to;
          for (std::size_t i = 0; i < m.source.size(); ++i) {
            from.push_back(key.positions[m.source[i]]);
            to.push_back(target.positions[m.target[i]]);
          }
          KeyFrameDeformer d(key, coarse);
          d.set_transform(fit_similarity(from, to, {}, false));
          d.set_landmarks(m.source, to);
          Mesh fitted;
          fitted.faces = key.faces;
          fitted.positions = d.deform(target, target_bvh, &fits[c].report);
          fits[c].distance = symmetric_distance(fitted);
          fits[c].positions = std::move(fitted.positions);
        }
      },
      /*min_chunk=*/1);
  PoseFit best;
  for (std::size_t c = 0; c < fits.size(); ++c)
    if (c == 0 || fits[c].distance < fits[best.candidate].distance ||
        std::isnan(fits[best.candidate].distance))
      best.candidate = c;
  best.landmarks = matches[best.candidate];
  best.coarse = fits[best.candidate].report;
  Mesh mid;
  mid.faces = key.faces;
  mid.positions = std::move(fits[best.candidate].positions);
  KeyFrameDeformer refine(mid, fine);
  best.positions = refine.deform(target, target_bvh, &best.fine);
  mid.positions = best.positions;
  best.distance = symmetric_distance(mid);
  best.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return best;
}

}  // namespace tempomesh
