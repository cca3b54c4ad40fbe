// A mesh's corners split where its UV seams cut it: what a GPU and glTF need (one UV per
// vertex). The glTF export (io/glb_export.h) and the browser's decoder (web/wasm) both split
// with this, so that they agree vertex for vertex.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <vector>

namespace tempomesh {

/// Render vertices: one per distinct (position, UV) pair of the faces' corners, numbered in the
/// order the faces first use them.
struct SeamSplit {
  std::vector<std::uint32_t> position;  ///< Of each render vertex: its position's index.
  std::vector<std::uint32_t> uv;        ///< Of each render vertex: its UV's index (0 without UVs).
  std::vector<std::uint32_t> indices;   ///< Three per face, into the render vertices.
};

/// Splits the corners of `faces` at the seams of `uv_faces` (one UV triangle per face; empty:
/// no UVs, every used position one render vertex). Throws MeshError when `uv_faces` is neither
/// empty nor one per face.
SeamSplit split_uv_seams(const std::vector<Tri>& faces, const std::vector<Tri>& uv_faces);

}  // namespace tempomesh
