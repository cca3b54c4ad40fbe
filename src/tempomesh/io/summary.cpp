#include "tempomesh/io/summary.h"

#include <algorithm>
#include <limits>
#include <set>

namespace tempomesh {

MeshSummary summarize_mesh(const Mesh& mesh) {
  MeshSummary s;
  s.topology = analyze_topology(mesh);
  s.uvs = mesh.uvs.size();
  s.normals = mesh.normals.size();
  s.colors = mesh.has_colors();
  s.texture = mesh.texture_path;
  s.bbox = bounding_box(mesh);
  s.units_guess = guess_units(s.bbox.diagonal());
  s.area = surface_area(mesh);
  s.edges = edge_stats(mesh);
  return s;
}

SequenceSummary summarize_sequence(const Sequence& sequence,
                                   const std::function<void(std::size_t, const MeshSummary&)>& on_frame) {
  SequenceSummary r;
  r.frames = sequence.size();
  r.min_vertices = r.min_faces = std::numeric_limits<std::size_t>::max();
  std::set<std::size_t> face_counts;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  std::size_t previous_faces = 0;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const Mesh mesh = sequence.load(i);
    const MeshSummary m = summarize_mesh(mesh);
    const std::size_t nv = mesh.positions.size(), nf = mesh.faces.size();
    r.min_vertices = std::min(r.min_vertices, nv);
    r.max_vertices = std::max(r.max_vertices, nv);
    r.min_faces = std::min(r.min_faces, nf);
    r.max_faces = std::max(r.max_faces, nf);
    face_counts.insert(nf);
    if (i > 0 && nf != previous_faces) ++r.face_count_changes;
    previous_faces = nf;
    lo = lo.cwiseMin(m.bbox.min);
    hi = hi.cwiseMax(m.bbox.max);
    r.all_closed = r.all_closed && m.topology.closed();
    r.all_manifold = r.all_manifold && m.topology.manifold();
    r.all_uv = r.all_uv && mesh.has_uvs();
    r.all_single_component = r.all_single_component && m.topology.components == 1;
    if (on_frame) on_frame(i, m);
  }
  r.distinct_face_counts = face_counts.size();
  if (r.frames > 0) {
    r.bbox.min = lo;
    r.bbox.max = hi;
  } else {
    r.min_vertices = r.min_faces = 0;
  }
  r.units_guess = guess_units(r.bbox.diagonal());
  return r;
}

}  // namespace tempomesh
