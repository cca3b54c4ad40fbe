// Isotropic, angle-controlled remeshing that keeps boundaries, sharp
// features and UV seams (the paper's Section 3.3).
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstddef>

namespace tempomesh {

/// Most vertices `remesh` makes (about 450 bytes each while remeshing: 2.2 GB).
inline constexpr double kMaxRemeshVertices = 5e6;

/// Options for `remesh`. Lengths are in the mesh's units, angles in degrees.
struct RemeshOptions {
  /// Target edge length; 0 derives it from `target_vertices` or `target_ratio`.
  double target_edge = 0.0;
  /// Target vertex count; used when `target_edge` is 0 and this is > 0.
  std::size_t target_vertices = 0;
  /// Target vertex count as a fraction of the input's; used when both above are 0. Default 0.5 (the paper's
  /// halving).
  double target_ratio = 0.5;
  /// Split / collapse / flip / relax / project rounds. Default 5.
  int iterations = 5;
  /// Triangles with an angle below `min_angle` or above `max_angle` get a final flip/collapse pass.
  double min_angle = 30.0;
  double max_angle = 120.0;
  /// Edges whose faces meet at a dihedral angle above this are kept as features, and vertices
  /// whose faces turn this far from their mean normal (tips) are not smoothed; 0 turns both off.
  /// Default 80: on captured, organic surfaces only real creases and tips are that sharp.
  double feature_angle = 80.0;
  /// A collapse is refused when the vertex it removes would end up farther
  /// than this (times the target edge) from the surface that replaces it:
  /// tips and thin parts keep their vertices. Default 0.25; a large value turns it off.
  double max_collapse_error = 0.25;
  /// Keep UV seams as constrained edges so every output triangle lies in one UV chart. Default on.
  bool keep_uv_seams = true;
};

/// Figures `remesh` reports.
struct RemeshReport {
  std::size_t vertices_in = 0, faces_in = 0, vertices_out = 0, faces_out = 0;
  double target_edge = 0.0;  ///< The edge length used (after steering towards a vertex target).
  double min_angle = 0.0, max_angle = 0.0;  ///< Over all output triangles, degrees.
  double fraction_min_angle_ok =
      0.0;  ///< Share of output triangles whose smallest angle >= options.min_angle.
  double edge_mean = 0.0, edge_stddev = 0.0;
  std::size_t short_features_dropped =
      0;  ///< Input edges over the feature angle left free: on feature lines shorter than 2 target edges.
  std::size_t feature_edges = 0;  ///< Constrained edges in the output (seams, features, boundary).
  // Repairs of the input (the remesher works around the rest: zero-area
  // faces and duplicate points are collapsed away like any short edge).
  std::size_t degenerate_faces_dropped = 0;  ///< Faces with a repeated vertex index.
  std::size_t non_manifold_edges_opened =
      0;  ///< Edges of more than two faces (or two of opposite orientation), left as boundary.
  std::size_t non_manifold_vertices_split =
      0;  ///< Extra vertex copies for vertices whose faces form several fans.
  std::size_t small_component_faces_dropped =
      0;  ///< Faces of components smaller than one target triangle (debris).
  double seconds = 0.0;
  /// Where the time went (seconds): input BVH and half-edge set-up, the loop's four steps, final angle pass,
  /// UV transfer.
  struct Phases {
    double setup = 0, split = 0, collapse = 0, flip = 0, relax = 0, angle = 0, uv = 0;
  } phases;
};

/// The remeshed surface and what was done.
struct RemeshResult {
  Mesh mesh;
  RemeshReport report;
};

/// Remeshes `input` (Botsch and Kobbelt's isotropic scheme: split edges longer
/// than 4/3 L, collapse those shorter than 4/5 L, flip towards valence 6,
/// tangential relaxation, projection onto the input; then a pass on the
/// triangles outside the angle bounds). Collapses are bounded in error
/// (`max_collapse_error`). Boundaries, feature edges and UV seams are
/// constrained: they are split and collapsed only along themselves and never
/// flipped; feature-line vertices slide along the input's lines, seam and
/// boundary vertices are not smoothed. UVs of the output are interpolated
/// inside each triangle's source chart; the texture path is kept. The input is
/// repaired on the way in (see RemeshReport). Throws MeshError on an empty input.
RemeshResult remesh(const Mesh& input, const RemeshOptions& options = {});

}  // namespace tempomesh
