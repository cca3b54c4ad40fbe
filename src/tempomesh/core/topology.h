// Combinatorial structure of a mesh: edges, components, manifoldness.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <utility>
#include <vector>

namespace tempomesh {

/// One undirected edge (v0 < v1) and how many faces use it.
struct Edge {
  std::uint32_t v0 = 0;
  std::uint32_t v1 = 0;
  std::uint32_t face_count = 0;
};

/// The unique undirected edges of the mesh, sorted by (v0, v1).
std::vector<Edge> unique_edges(const Mesh& mesh);

/// Vertex adjacency with edge lengths, compressed rows: the neighbours of v are
/// next[first[v] .. first[v + 1]), at distances length[...].
struct VertexAdjacency {
  std::vector<std::uint32_t> first, next;
  std::vector<double> length;
};
VertexAdjacency vertex_adjacency(const Mesh& mesh);

/// The faces around each vertex, compressed rows: those of v are
/// face[first[v] .. first[v + 1]), in face order. Faces with a corner out of
/// range are left out.
struct VertexFaces {
  std::vector<std::uint32_t> first, face;
};
VertexFaces vertex_faces(const Mesh& mesh);

/// Label of the connected component (through shared vertices) of every face;
/// labels are 0..count-1 in order of first appearance. Returns the labels and `count`.
std::vector<std::uint32_t> face_components(const Mesh& mesh, std::size_t* count);

/// Label of the UV chart (connected through shared UV indices) of every face,
/// 0..count-1 in order of first appearance; empty (and `count` 0) without UVs.
std::vector<std::uint32_t> face_uv_charts(const Mesh& mesh, std::size_t* count = nullptr);

/// A connected set of vertices: how many, and their area (each vertex a third of the area of
/// every face around it).
struct VertexPatch {
  std::size_t vertices = 0;
  double area = 0.0;
};

/// The largest connected patch of the `marked` vertices (one flag per vertex), connected
/// through face edges whose two ends are both marked; by area. Empty when none is marked.
VertexPatch largest_marked_patch(const Mesh& mesh, const std::vector<bool>& marked);

/// The topology of a mesh's parts that matter: per connected component of at least
/// `min_component_share` of the mesh's area, its Euler characteristic (V - E + F; 2 - 2g for a
/// closed orientable surface of genus g) and its boundary loops at least `min_loop_edges`
/// edges long; shorter loops are capped, as if filled (a missing triangle or two in a
/// capture is not a hole that matters). Two frames of one surface whose triangulations
/// differ have equal signatures; an arm that touches the body (a handle), a part that splits
/// off or a hole that opens changes it.
struct TopologySignature {
  struct Part {
    long euler = 0;
    std::size_t loops = 0;
    bool operator==(const Part&) const = default;
    bool operator<(const Part& o) const { return euler != o.euler ? euler < o.euler : loops < o.loops; }
  };
  std::vector<Part> parts;  ///< Sorted, so that equal topologies compare equal.
  bool operator==(const TopologySignature&) const = default;
};
struct TopologySignatureOptions {
  double min_component_share = 0.01;  ///< Of the total area. Default 1 %.
  std::size_t min_loop_edges = 8;     ///< Shorter boundary loops are left out. Default 8.
  /// Handles with a loop round them shorter than this share of the bounding-box diagonal are
  /// closed, as if filled (`small_handles`): a reconstruction's thin bridges where two parts
  /// nearly touch, open in one frame and not the next. 0: every handle counts. Default 0.1.
  double min_handle_loop = 0.1;
};
TopologySignature topology_signature(const Mesh& mesh, const TopologySignatureOptions& options = {});

/// Handles of each connected component (`face_components` labels) that a loop shorter than
/// about `loop` goes round (a thin bridge, a tunnel): the genus a component loses when every
/// geodesic ball of radius `loop` (edge-graph distances, from seeds `loop` / 2 apart) is cut
/// out and its boundary loops capped, counted once per cluster of overlapping balls. Loops
/// shorter than `loop` are found for certain, up to twice as long may be. Balls that meet the
/// mesh's boundary or a non-manifold edge are not measured.
std::vector<long> small_handles(const Mesh& mesh, double loop);

/// What `analyze_topology` finds.
struct TopologyReport {
  std::size_t vertices = 0;
  std::size_t faces = 0;
  std::size_t edges = 0;                  ///< Unique undirected edges.
  std::size_t boundary_edges = 0;         ///< Edges with one face.
  std::size_t non_manifold_edges = 0;     ///< Edges with three or more faces.
  std::size_t non_manifold_vertices = 0;  ///< Vertices whose faces form more than one fan.
  std::size_t isolated_vertices = 0;      ///< Vertices no face uses.
  std::size_t components = 0;             ///< Connected components of the faces.
  std::size_t degenerate_faces = 0;       ///< Faces of (near) zero area, relative to the mean edge.
  std::size_t uv_charts = 0;              ///< Connected components in UV index space (0 without UVs).
  std::size_t uv_seam_edges = 0;          ///< Interior edges whose two faces disagree on UV indices.
  long euler_characteristic = 0;          ///< V - E + F over the used vertices.

  [[nodiscard]] bool closed() const { return boundary_edges == 0; }
  [[nodiscard]] bool manifold() const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
};

/// Counts edges, boundaries, non-manifold elements, components and UV charts.
/// Runs in O(F log F).
TopologyReport analyze_topology(const Mesh& mesh);

}  // namespace tempomesh
