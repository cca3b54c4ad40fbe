#include "tempomesh/core/mesh.h"

#include "tempomesh/core/error.h"

#include <fmt/format.h>

#include <cmath>

namespace tempomesh {
namespace {

void check_index_triangles(const std::vector<Tri>& tris, std::size_t value_count, std::size_t face_count,
                           const char* what, const std::string& source) {
  if (tris.size() != face_count) {
    throw MeshError(
        fmt::format("{}: {} index triangles: {} for {} faces", source, what, tris.size(), face_count));
  }
  for (std::size_t f = 0; f < tris.size(); ++f) {
    for (std::uint32_t i : tris[f]) {
      if (i >= value_count) {
        throw MeshError(
            fmt::format("{}: face {}: {} index {} out of range (have {})", source, f, what, i, value_count));
      }
    }
  }
}

}  // namespace

void validate(const Mesh& mesh, const std::string& source) {
  if (mesh.positions.empty()) throw MeshError(fmt::format("{}: mesh has no vertices", source));
  if (mesh.faces.empty()) throw MeshError(fmt::format("{}: mesh has no faces", source));
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!mesh.positions[v].allFinite()) {
      throw MeshError(fmt::format("{}: vertex {} has a non-finite coordinate", source, v));
    }
  }
  const std::size_t nv = mesh.positions.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    for (std::uint32_t i : t) {
      if (i >= nv) {
        throw MeshError(fmt::format("{}: face {}: vertex index {} out of range (have {})", source, f, i, nv));
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      throw MeshError(fmt::format("{}: face {} repeats a vertex ({} {} {})", source, f, t[0], t[1], t[2]));
    }
  }
  if (!mesh.uvs.empty()) {
    check_index_triangles(mesh.uv_faces, mesh.uvs.size(), mesh.faces.size(), "uv", source);
    for (std::size_t i = 0; i < mesh.uvs.size(); ++i) {
      if (!mesh.uvs[i].allFinite()) {
        throw MeshError(fmt::format("{}: uv {} is not finite", source, i));
      }
    }
  } else if (!mesh.uv_faces.empty()) {
    throw MeshError(fmt::format("{}: uv index triangles without uvs", source));
  }
  if (!mesh.normals.empty()) {
    check_index_triangles(mesh.normal_faces, mesh.normals.size(), mesh.faces.size(), "normal", source);
  } else if (!mesh.normal_faces.empty()) {
    throw MeshError(fmt::format("{}: normal index triangles without normals", source));
  }
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.positions.size()) {
    throw MeshError(
        fmt::format("{}: {} colours for {} vertices", source, mesh.colors.size(), mesh.positions.size()));
  }
}

}  // namespace tempomesh
