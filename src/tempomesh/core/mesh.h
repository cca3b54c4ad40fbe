// Triangle mesh: the one data structure every pipeline stage reads and writes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

/// Three indices of one triangle, counter-clockwise seen from outside.
using Tri = std::array<std::uint32_t, 3>;

/// 8-bit RGB colour.
using Rgb = std::array<std::uint8_t, 3>;

/// An indexed triangle mesh whose attributes are indexed per corner.
///
/// Positions and their faces describe the surface; UVs and normals have index
/// triangles of their own (`uv_faces`, `normal_faces`), one per face, so a UV
/// seam (two UVs at one position) does not cut the surface apart, as in an OBJ
/// `f v/vt/vn` file. An attribute is present when its value array is not empty;
/// its index triangles then have exactly `faces.size()` entries.
struct Mesh {
  std::vector<Vec3> positions;    ///< #V points, in the file's units.
  std::vector<Tri> faces;         ///< #F triangles indexing `positions`.
  std::vector<Vec2> uvs;          ///< #T texture coordinates (u right, v up).
  std::vector<Tri> uv_faces;      ///< #F triangles indexing `uvs`, or empty.
  std::vector<Vec3> normals;      ///< #N unit normals.
  std::vector<Tri> normal_faces;  ///< #F triangles indexing `normals`, or empty.
  std::vector<Rgb> colors;        ///< #V vertex colours, or empty.
  std::string
      texture_path;  ///< Base-colour image, absolute or relative to the working directory; may be empty.
  std::string material_name;  ///< Name of the material (OBJ `usemtl`), may be empty.
  /// An embedded base-colour image's encoded bytes (PNG or JPEG: a glTF
  /// bufferView or data: URI) when `texture_path` is empty; null otherwise.
  /// Shared between copies (frames of one glTF clip share their image).
  std::shared_ptr<const std::string> texture_data;

  [[nodiscard]] std::size_t vertex_count() const { return positions.size(); }
  [[nodiscard]] std::size_t face_count() const { return faces.size(); }
  [[nodiscard]] bool has_uvs() const { return !uvs.empty(); }
  /// Names a texture file or embeds one (io/image.h's `load_texture` reads either).
  [[nodiscard]] bool has_texture() const { return !texture_path.empty() || texture_data != nullptr; }
  [[nodiscard]] bool has_normals() const { return !normals.empty(); }
  [[nodiscard]] bool has_colors() const { return !colors.empty(); }
  [[nodiscard]] bool empty() const { return positions.empty() || faces.empty(); }
};

/// Checks the invariants documented on `Mesh`: finite coordinates, every index
/// in range, attribute index arrays sized to the faces, no face repeating a
/// vertex index. Throws `MeshError` naming `source` and the first offending
/// element. An empty mesh (no vertices or no faces) is an error.
void validate(const Mesh& mesh, const std::string& source);

}  // namespace tempomesh
