// Meshes coloured by signed distance, as CloudCompare shows C2M results.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/io/io.h"

#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh {

/// Colour of signed distance `d` on a blue - green - yellow - red ramp:
/// green at 0, red at +scale and beyond, blue at -scale and beyond.
Rgb error_color(double d, double scale);

/// `mesh` (positions and faces) with vertex colours that show `distances` (one
/// per vertex) on the `error_color` ramp, saturating at +-`scale`. Throws
/// MeshError when the counts differ.
Mesh error_map(const Mesh& mesh, const std::vector<double>& distances, double scale);

/// The files of `error_map(mesh, distances, scale)` at `path` (io.h's `format_mesh`): a PLY
/// also carries `distances` per vertex as MeshLab's vertex quality and as CloudCompare's
/// scalar field `name` (`WriteOptions::vertex_quality`), which both show with their own
/// colour ramps and histograms. Throws MeshError when the counts differ.
std::vector<FileContent> format_error_map(const std::filesystem::path& path, const Mesh& mesh,
                                          const std::vector<double>& distances, double scale,
                                          const std::string& name = "signed_distance");

/// Writes the files of `format_error_map`, each all or nothing.
void write_error_map(const std::filesystem::path& path, const Mesh& mesh,
                     const std::vector<double>& distances, double scale);

}  // namespace tempomesh
