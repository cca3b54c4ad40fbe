// Reading and writing single meshes; the format follows the file extension.
#pragma once

#include "tempomesh/core/mesh.h"

#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `read_mesh`.
struct ReadOptions {
  /// glTF: merge vertices with identical positions (glTF splits them at UV and
  /// normal seams) so that the surface is one connected manifold; UVs keep
  /// their own indices. Default on.
  bool weld_positions = true;
  /// Keep normals found in the file. Default on.
  bool read_normals = true;
  /// The file's UVs count v from the top of the image (glTF's convention, which
  /// Draco files made for the web keep, as the Liam capture's do): turn them to
  /// `Mesh`'s v up (v' = 1 - v). glTF files are always turned; this is for the
  /// other formats. Default off (OBJ, PLY and OFF put v = 0 at the bottom).
  bool uv_from_top = false;
};

/// Reads `.obj` (+ `.mtl`), `.ply`, `.off`, `.gltf`/`.glb` (the default scene, as
/// one mesh) or `.drc`. Polygons are fan-triangulated; faces that repeat a
/// vertex index are dropped. The result passes `validate`. Throws `IoError`
/// whose message starts with the path (and the line or element at fault).
Mesh read_mesh(const std::filesystem::path& path, const ReadOptions& options = {});

/// Options for `write_mesh`.
struct WriteOptions {
  bool write_uvs = true;      ///< Write UVs (OBJ `vt`, PLY texcoords) when the mesh has them.
  bool write_normals = true;  ///< Write normals when the mesh has them.
  bool write_colors = true;   ///< PLY: write vertex colours when the mesh has them.
  /// OBJ and OFF: each coordinate written with the fewest decimals that keep it within this
  /// distance of its value (mesh units), e.g. a decoded stream's tolerance / 100 (`decode`);
  /// 0: exact, the shortest text that reads back as the same number. Default 0.
  double position_resolution = 0.0;
  /// OBJ: the same for texture coordinates. Default 0 (exact).
  double uv_resolution = 0.0;
  /// PLY: one scalar per vertex, written twice: as the float property `quality` (MeshLab's
  /// vertex quality) and as `scalar_<vertex_quality_name>` (CloudCompare's convention: it
  /// loads the scalar field `<vertex_quality_name>`); empty: none. Other formats ignore it.
  /// Its size must be the vertex count (writing a PLY throws IoError otherwise).
  std::vector<float> vertex_quality;
  /// Letters, digits and underscores. Default "quality".
  std::string vertex_quality_name = "quality";
};

/// One file's name and bytes.
struct FileContent {
  std::filesystem::path path;
  std::string bytes;
};

/// The files `write_mesh` would write, in memory: `.obj` (with a `.mtl` beside
/// it when the mesh has UVs and a texture), binary little-endian `.ply` or
/// `.off`. Coordinates are exact (shortest round-trip form). For callers that
/// commit several outputs together (core/files.h's OutputSet). Throws `IoError`
/// on an unknown extension.
std::vector<FileContent> format_mesh(const std::filesystem::path& path, const Mesh& mesh,
                                     const WriteOptions& options = {});

/// Writes the files of `format_mesh`, each all or nothing (a temporary beside
/// it, renamed into place). Returns the files written (`path`, and the `.mtl`).
/// Throws `IoError` on an unknown extension or a write failure.
std::vector<std::filesystem::path> write_mesh(const std::filesystem::path& path, const Mesh& mesh,
                                              const WriteOptions& options = {});

/// The files `write_mesh(path, ...)` may write: `path`, and for an OBJ its `.mtl` (for a
/// run's check of its outputs before any work).
std::vector<std::filesystem::path> mesh_files(const std::filesystem::path& path);

/// Throws the IoError `write_mesh` would throw for an extension it cannot write,
/// so a command can refuse a bad output path before doing any work.
void check_writable_mesh_path(const std::filesystem::path& path);

/// True when `read_mesh` knows the extension of `path` (case-insensitive).
bool is_mesh_file(const std::filesystem::path& path);

/// The extensions `read_mesh` accepts, lower case with the dot.
const std::vector<std::string>& readable_extensions();

}  // namespace tempomesh
