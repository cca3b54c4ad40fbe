// What a mesh or a sequence holds (what `tempomesh info` reports): counts,
// extent, topology, and over a sequence how the frames differ.
#pragma once

#include "tempomesh/core/geometry.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/sequence.h"

#include <cstddef>
#include <functional>
#include <string>

namespace tempomesh {

/// One mesh described.
struct MeshSummary {
  TopologyReport topology;  ///< Vertices, faces, edges, components, boundaries, UV charts...
  std::size_t uvs = 0, normals = 0;
  bool colors = false;
  std::string texture;  ///< The texture file the mesh names (empty: none).
  BoundingBox bbox;
  std::string units_guess;  ///< `guess_units` of the diagonal.
  double area = 0.0;        ///< In squared file units.
  EdgeStats edges;
};
MeshSummary summarize_mesh(const Mesh& mesh);

/// A sequence described: ranges over its frames.
struct SequenceSummary {
  std::size_t frames = 0;
  std::size_t min_vertices = 0, max_vertices = 0, min_faces = 0, max_faces = 0;
  std::size_t distinct_face_counts = 0;  ///< How many different face counts the frames have.
  std::size_t face_count_changes = 0;    ///< Consecutive frames whose face counts differ.
  BoundingBox bbox;                      ///< Over all frames.
  std::string units_guess;               ///< `guess_units` of that box's diagonal.
  bool all_uv = true, all_closed = true, all_manifold = true, all_single_component = true;
};

/// Reads every frame once (one at a time) and summarises it; `on_frame(i,
/// summary)` is called after each. Throws IoError naming the frame's file on
/// bad input.
SequenceSummary summarize_sequence(const Sequence& sequence,
                                   const std::function<void(std::size_t, const MeshSummary&)>& on_frame = {});

}  // namespace tempomesh
